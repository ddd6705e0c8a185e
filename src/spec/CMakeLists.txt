# The episode spec: its value types, the key table, the YAML codecs and loader, and the stages' options.
pvsim_stage(spec DEPS pvsim_servo pvsim_control pvsim_vision pvsim_render pvsim_world yaml-cpp
  INTERNAL_HEADERS spec_codecs.h spec_keys.h)
