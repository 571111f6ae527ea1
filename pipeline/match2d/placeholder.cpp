// 2-D sorting mode: NCC and shape template matching, part classification.
