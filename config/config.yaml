# The one configuration of the pipeline, validated against workflow/schemas/config.schema.yaml.
# Every seed, target, threshold and filter setting the stages use lives here.

# Master seed; stages derive their own streams from it unless they set their own.
seed: 2006

recording:
  # simulated periods recorded per network (MCAP + rerun .rrd)
  periods: 3

report:
  # order of the report's sections (each a stage's results/<stage>/section.html)
  sections: [gait, half_centre, stage1, stage2, canonical, human]

gait: {}

half_centre: {}

stage1: {}

stage2: {}

canonical: {}

human: {}
