# Unit file, sysusers and tmpfiles snippets for pickvisiond.
