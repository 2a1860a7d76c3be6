# dozer::can — CAN frame codecs for config/can/dozer.dbc, safety counter/CRC checking, and the
# SocketCAN and UDP-tunnel transports.
dozer_add_library(
  NAME can
  SOURCES src/messages.cpp src/safety.cpp src/socketcan.cpp src/udp_tunnel.cpp src/dbc.cpp
  TESTS test/signal_test.cpp test/messages_test.cpp test/safety_test.cpp test/dbc_test.cpp
        test/socketcan_test.cpp test/udp_tunnel_test.cpp)
