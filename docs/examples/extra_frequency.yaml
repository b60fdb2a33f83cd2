# docs/howto.md: an oscillator at 1.3 Hz beside the thesis grid (stage 1 seeds it from the nearest one)
stage1:
  extra_frequencies_hz: [1.1, 1.3]
