# 3-D identification from edge-segment patches (third mode): not built yet.
