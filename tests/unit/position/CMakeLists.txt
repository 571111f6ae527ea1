# Unit tests of position.
