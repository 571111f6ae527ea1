# Unit tests of match2d.
