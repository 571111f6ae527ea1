# The cell simulator (scene bundles, stereo.yaml, cell.yaml) used by 'pickvision simulate'.
