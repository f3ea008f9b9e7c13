# pickplace::driver: the arm's packet protocol, the transports (USB HID through hidapi, UDP) and
# the ArmDriver with its safety checks and execution monitoring. The simulated arm that answers
# the same packets lives in the twin (sim/).
pickplace_add_library(NAME driver
  SOURCES
    src/protocol.cc
    src/clock.cc
    src/transport.cc
    src/udp_transport.cc
    src/hid_transport.cc
    src/arm_driver.cc
    src/stream_session.cc
  DEPS pickplace::motion pickplace::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt PkgConfig::HIDAPI)
