// Calibration algorithms: stereo (chessboard), camera-to-robot (rigid 3-D), image-to-robot (planar affine).
