# dozer::can — CAN frame codecs for config/can/dozer.dbc, safety counter/CRC checking, and the
# SocketCAN and UDP-tunnel transports.
dozer_add_library(
  NAME can
  SOURCES src/messages.cpp src/safety.cpp src/socketcan.cpp src/udp_tunnel.cpp src/dbc.cpp
          src/open.cpp src/candump.cpp
  TESTS test/signal_test.cpp test/messages_test.cpp test/safety_test.cpp test/dbc_test.cpp
        test/socketcan_test.cpp test/udp_tunnel_test.cpp test/open_test.cpp test/candump_test.cpp)

# Proves the real-time paths (encode, decode, safety check, tunnel send/receive) do not allocate;
# a separate binary because the hook replaces the global allocator.
dozer_add_test(NAME can_noalloc_test SOURCES test/noalloc_test.cpp DEPS dozer_can dozer_rt_alloc_hook)

dozer_add_benchmark(NAME bench_can SOURCES bench/can_bench.cpp DEPS dozer_can)
