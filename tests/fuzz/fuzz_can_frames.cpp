// Every CAN frame decoder (hal/canopen/cia301.hpp: heartbeat, EMCY, SDO;
// ft_sensor.hpp: the F/T sensor's frame; hal/can/error_frame.hpp: SocketCAN's
// error frames) on any frame the bus could deliver. Properties: a decoded
// heartbeat, EMCY or SDO names a valid node (1..127) and one of its own
// states; an SDO segment carries 0..7 bytes and an expedited transfer 0..4; a
// frame that is not a standard 11-bit data frame never decodes as CANopen.
#include "fuzz_support.hpp"

#include "backdrive/hal/can/error_frame.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/ft_sensor.hpp"

#include <cstring>

using namespace backdrive::hal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  can::Frame f{};
  std::memcpy(&f.can_id, data, 4);
  f.len = data[4];  // any length byte, as a broken driver could hand over (> 8 too)
  std::memcpy(f.data, data + 5, std::min<std::size_t>(size - 5, sizeof f.data));
  const bool standard_data = (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) == 0U;
  if (const auto hb = canopen::decode_heartbeat(f)) {
    backdrive::fuzz::check(standard_data && canopen::valid_node(hb->node), "a heartbeat from no valid node");
    const auto s = static_cast<int>(hb->state);
    backdrive::fuzz::check(s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F, "a heartbeat state CiA 301 does not have");
  }
  if (const auto em = canopen::decode_emcy(f)) {
    backdrive::fuzz::check(standard_data && canopen::valid_node(em->node) && f.len == 8, "an EMCY from no valid node");
  }
  if (const auto sdo = canopen::decode_sdo(f)) {
    backdrive::fuzz::check(standard_data && canopen::valid_node(sdo->node) && f.len == 8, "an SDO from no valid node");
    backdrive::fuzz::check(sdo->data_len <= canopen::kSdoSegmentBytes, "an SDO segment of more than 7 bytes");
    backdrive::fuzz::check(sdo->size <= 4, "an expedited SDO of more than 4 bytes");
  }
  canopen::FtFrame ft;
  if (canopen::decode_ft_frame(f, 0x1B0, ft)) {
    backdrive::fuzz::check(standard_data && f.len == canopen::kFtFrameBytes, "an F/T frame that is not 8 data bytes");
  }
  const auto err = can::decode_error_frame(f);
  if (!can::is_error_frame(f)) {
    backdrive::fuzz::check(!err.bus_off && !err.no_ack && !err.counts_valid, "a data frame decoded as an error frame");
  }
  return 0;
}
