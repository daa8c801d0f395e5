// The SocketCAN bus on the host (issue 11): the error frames' decoding and
// the bus state they leave, and opening refused with a message that says what
// to do. Frames through the real kernel stack are tested in the VM
// (tests/vm/test_socketcan_vm.cpp, ctest -L vm).

#include "backdrive/hal/can/error_frame.hpp"
#include "backdrive/hal/socketcan/socketcan_bus.hpp"

#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <string>

namespace {

using namespace backdrive::hal::can;

::can_frame error_frame(std::uint32_t classes, std::initializer_list<std::pair<int, std::uint8_t>> data = {}) {
  ::can_frame f{};
  f.can_id = CAN_ERR_FLAG | classes;
  f.len = CAN_ERR_DLC;
  for (const auto& [i, v] : data) f.data[i] = v;
  return f;
}

TEST(CanErrorFrame, DecodesEachClassAsTheKernelSendsIt) {
  // What a controller's driver sends on going error passive (can_change_state()):
  // CAN_ERR_CRTL | CAN_ERR_CNT, data[1] the passive bits, data[6..7] the counters.
  const ErrorFrame passive =
      decode_error_frame(error_frame(CAN_ERR_CRTL | CAN_ERR_CNT, {{1, CAN_ERR_CRTL_TX_PASSIVE}, {6, 128}, {7, 3}}));
  EXPECT_TRUE(passive.error_passive);
  EXPECT_FALSE(passive.error_warning);
  EXPECT_FALSE(passive.bus_off);
  EXPECT_TRUE(passive.counts_valid);
  EXPECT_EQ(passive.tx_error_count, 128);
  EXPECT_EQ(passive.rx_error_count, 3);

  const ErrorFrame warning = decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_WARNING}}));
  EXPECT_TRUE(warning.error_warning);
  EXPECT_FALSE(warning.error_passive);
  EXPECT_FALSE(warning.counts_valid);

  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_BUSOFF)).bus_off);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_RESTARTED)).restarted);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_PROT, {{2, CAN_ERR_PROT_STUFF}})).protocol_violation);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_ACK)).no_ack);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_TX_TIMEOUT)).tx_timeout);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_TRX)).transceiver);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_LOSTARB)).lost_arbitration);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_RX_OVERFLOW}})).controller_overflow);
  EXPECT_TRUE(decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}})).back_to_active);
}

TEST(CanErrorFrame, ADataFrameOrAShortErrorFrameClaimsNoDetail) {
  ::can_frame data{};
  data.can_id = CAN_ERR_BUSOFF;  // the class bit without CAN_ERR_FLAG: a data frame with id 0x040
  data.len = 8;
  data.data[1] = 0xFF;
  const ErrorFrame none = decode_error_frame(data);
  EXPECT_FALSE(none.bus_off);
  EXPECT_FALSE(none.error_passive);
  EXPECT_FALSE(is_error_frame(data));
  // a short error frame (not the kernel's): the classes count, the detail bytes it lacks do not
  ::can_frame shorter = error_frame(CAN_ERR_CRTL | CAN_ERR_CNT | CAN_ERR_BUSOFF, {{1, 0xFF}, {6, 200}});
  shorter.len = 2;
  const ErrorFrame cut = decode_error_frame(shorter);
  EXPECT_TRUE(cut.bus_off);
  EXPECT_FALSE(cut.error_passive);
  EXPECT_FALSE(cut.counts_valid);
}

TEST(CanErrorFrame, BusOffHoldsUntilTheControllerRestartsAndPassiveUntilActive) {
  BusErrorState state;
  state.apply(decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_TX_PASSIVE}})));
  EXPECT_TRUE(state.error_passive);
  state.apply(decode_error_frame(error_frame(CAN_ERR_PROT)));
  state.apply(decode_error_frame(error_frame(CAN_ERR_ACK)));
  EXPECT_TRUE(state.error_passive);  // other classes do not clear it
  EXPECT_EQ(state.protocol_violations, 1U);
  EXPECT_EQ(state.no_acks, 1U);
  state.apply(decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}})));
  EXPECT_FALSE(state.error_passive);
  state.apply(decode_error_frame(error_frame(CAN_ERR_BUSOFF)));
  EXPECT_TRUE(state.bus_off);
  state.apply(decode_error_frame(error_frame(CAN_ERR_CRTL, {{1, CAN_ERR_CRTL_ACTIVE}})));
  EXPECT_TRUE(state.bus_off) << "only a restart ends bus-off";
  state.apply(decode_error_frame(error_frame(CAN_ERR_RESTARTED)));
  EXPECT_FALSE(state.bus_off);
}

// Whether this kernel can open a CAN_RAW socket at all (this machine's cannot).
bool kernel_has_af_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

TEST(SocketCanBus, OpeningSaysWhatIsMissingAndWhatToDo) {
  try {
    SocketCanBus bus("bdnosuch0");
    FAIL() << "opened a CAN interface that does not exist";
  } catch (const CanOpenError& e) {
    const std::string what = e.what();
    if (kernel_has_af_can()) {
      EXPECT_NE(what.find("no CAN interface 'bdnosuch0'"), std::string::npos) << what;
      EXPECT_NE(what.find("type vcan"), std::string::npos) << what;
    } else {
      EXPECT_NE(what.find("this kernel has no AF_CAN"), std::string::npos) << what;
      EXPECT_NE(what.find("modprobe can can_raw"), std::string::npos) << what;
      EXPECT_NE(what.find("--hal sim"), std::string::npos) << what;
    }
  }
}

TEST(SocketCanBus, RefusesANameThatCannotBeAnInterface) {
  for (const std::string& name : {std::string(), std::string(IFNAMSIZ, 'c')}) {
    try {
      SocketCanBus bus(name);
      FAIL() << "opened '" << name << "'";
    } catch (const CanOpenError& e) {
      EXPECT_NE(std::string(e.what()).find("is not an interface name"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
