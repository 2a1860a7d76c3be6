# dozer-mapping configuration. Unknown keys are errors; every key is optional (defaults shown).
dds:
  domain: 42                  # DDS domain id
  profile_file: ""            # Fast DDS XML; empty: $DOZER_FASTDDS_PROFILE or deploy/fastdds/loopback.xml
  profile: dozer_participant  # participant profile in that file
log:
  level: info                 # trace | debug | info | warn | error
health:
  period_s: 0.5               # [s] Health publication period (2 Hz)
