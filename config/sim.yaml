# dozer-sim configuration (the run itself comes from the command line: --scenario, --machine,
# --seed, --out, --speed, --duration, --open-loop; docs/simulator.md "Running dozer-sim").
# Unknown keys are errors; every key is optional (defaults shown).
dds:
  domain: 42                  # DDS domain id
  profile_file: ""            # Fast DDS XML; empty: $DOZER_FASTDDS_PROFILE or deploy/fastdds/loopback.xml
  profile: dozer_participant  # participant profile in that file
log:
  level: info                 # trace | debug | info | warn | error
health:
  period_s: 0.5               # [s] Health publication period (2 Hz)
sim:
  step: 0.005                 # [s] plant time per real-time cycle (the plant steps 1 ms inside)
  truth_rate_hz: 50.0         # [Hz] rows of truth.csv
  hst_charge_pressure: 2.5e6  # [Pa] HST low-side pressure written in HST_PRESSURE (p_B when driving forward)
  valve_frame_timeout: 0.05   # [s] a LIFT_VALVE_CMD stamped longer ago than this is stale
  can:                        # UDP CAN tunnel on 127.0.0.1 (docs/protocols.md)
    bind_port: 29510          # dozer-sim's end
    peer_port: 29511          # dozer-control's end (its config must bind this port and send to 29510)
  nmea:
    port: 29520               # dozer-control's NMEA UDP port on 127.0.0.1
    bind_port: 29519          # dozer-sim sends from 127.0.0.1:29519 (control's rt.nmea udp:29520:29519 takes only this sender)
    geoid_separation: 18.0    # [m] GGA geoid separation (altitude MSL = ellipsoidal height - this)
  lidar:
    frame_id: s               # PointCloud2 header.frame_id
    keep_no_return: false     # true: beams without a return stay in the cloud (NaN, is_dense false)
  realtime:
    lock_memory: false        # mlockall (needs CAP_IPC_LOCK)
    fifo_priority: 0          # SCHED_FIFO priority of the plant thread; 0: normal scheduling
  operator:                   # the simulated operator station (HMI) on rt/dozer/operator/command
    publish: true             # false: no OperatorCommand at all (a test or a real HMI plays the operator)
    rate_hz: 10.0             # [Hz] heartbeat: the command re-published with seq + 1 and a new stamp
