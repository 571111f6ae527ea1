# pickvision-gvsim: GigE Vision camera simulator on Aravis's ArvGvFakeCamera.
