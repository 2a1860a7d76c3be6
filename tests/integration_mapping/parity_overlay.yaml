# mapper_parity_test: merged over config/mapping.yaml by both sides of the test (dozer-mapping
# with --overlay, the in-process MappingPipeline with config::Overrides), so the mapping core's
# parameters and the filter backend are the shipped ones on both.
health:
  period_s: 0.05       # [s] the test paces its frames on frames_integrated
store:
  directory: "off"     # no tiles from an earlier run
intake:
  queue_depth: 32      # > the test's window of frames in flight: the queue never drops one
  pose_wait: 2.0       # [s] a frame never goes ahead without the states the test sent before it
publish:
  tile_period: 0.2     # [s]
mapping:
  path:
    period: 0.25       # [s] several fits while the recording is fed, each one replayed in-process
  pose:
    max_future: 10.0   # [s] the 8 s recording is stamped from "now" and fed faster than real time
