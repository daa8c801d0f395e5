#pragma once
// PDOs (CiA 301 §7.2.2, objects 1400h-1BFFh): what a PDO carries and how its
// parameters are written, and backdrive's one PDO layout for cyclic
// synchronous torque (CiA 402 mode 10).
//
// A PDO is described by its communication parameter (14xxh for an RPDO,
// 18xxh for a TPDO; sub 1 the COB-ID, bit 31 set = not valid; sub 2 the
// transmission type) and its mapping parameter (16xxh / 1Axxh; sub 0 the
// number of mapped objects, subs 1..n each index << 16 | sub << 8 | bit
// length). The objects are packed little-endian in mapping order.
//
// kCyclicTorquePdos is the layout backdrive's master writes into every drive
// at bring-up (drive_master.hpp) and decodes in operation, and that the bus
// load is computed from (canopen_device.hpp): the one table of it. The
// simulated drive (sim_drive.hpp) does not know it; it packs whatever its
// mapping objects say, as a real drive does.

#include "backdrive/hal/canopen/cia301.hpp"

#include <array>
#include <cstdint>

namespace backdrive::hal::canopen {

/// One mapped object: index, sub-index and length in bits (a multiple of 8 here).
struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
  const char* name = "";  // for messages

  /// The mapping parameter's value (CiA 301 §7.5.2.36): index << 16 | sub << 8 | bits.
  constexpr std::uint32_t word() const noexcept {
    return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
  }
};

/// The CiA 301 limit of a classic frame: 64 bits of mapped objects.
inline constexpr int kPdoMaxBits = 64;
/// The most objects backdrive maps into one PDO (the layout needs 3).
inline constexpr int kPdoMaxEntries = 4;

/// One PDO: receive (RPDO, master → drive) or transmit (TPDO, drive → master), number 1..4.
struct PdoLayout {
  bool transmit = false;
  int number = 1;
  std::uint8_t transmission_type = 1;  // 0-240: synchronous (a TPDO every n-th SYNC; an RPDO applied at SYNC)
  std::array<PdoEntry, kPdoMaxEntries> entries{};
  int count = 0;
  const char* name = "";

  constexpr std::uint16_t communication_index() const noexcept {
    return static_cast<std::uint16_t>((transmit ? 0x1800 : 0x1400) + number - 1);
  }
  constexpr std::uint16_t mapping_index() const noexcept {
    return static_cast<std::uint16_t>((transmit ? 0x1A00 : 0x1600) + number - 1);
  }
  /// The predefined connection set's COB-ID for this node (CiA 301 §7.3.5).
  constexpr std::uint32_t cob_id(int node) const noexcept {
    return (transmit ? kTpdoBase[number - 1] : kRpdoBase[number - 1]) + static_cast<std::uint32_t>(node);
  }
  constexpr int bytes() const noexcept {
    int bits = 0;
    for (int i = 0; i < count; ++i) bits += entries[static_cast<std::size_t>(i)].bits;
    return bits / 8;
  }
  /// The byte offset of index:sub in the frame, or -1 if it is not mapped.
  constexpr int offset_of(std::uint16_t index, std::uint8_t sub = 0) const noexcept {
    int bits = 0;
    for (int i = 0; i < count; ++i) {
      const PdoEntry& e = entries[static_cast<std::size_t>(i)];
      if (e.index == index && e.sub == sub) return bits / 8;
      bits += e.bits;
    }
    return -1;
  }
};

/// The COB-ID bit that marks a PDO not valid (CiA 301 §7.5.2.35).
inline constexpr std::uint32_t kPdoNotValid = 0x80000000U;
/// Bit 30 of a TPDO's COB-ID: no RTR allowed on this PDO (kept as the drive has it).
inline constexpr std::uint32_t kPdoNoRtr = 0x40000000U;

/// backdrive's cyclic synchronous torque layout (docs/can.md, "Object dictionary"):
///   RPDO1 (200h + node, 4 bytes): controlword 6040h, target torque 6071h (‰ of rated); applied at the next SYNC
///   TPDO1 (180h + node, 8 bytes): statusword 6041h, position actual 6064h, torque actual 6077h; every SYNC
///   TPDO2 (280h + node, 4 bytes): velocity actual 606Ch; every SYNC
/// Every other PDO of the drive is switched off (COB-ID not valid) at bring-up.
inline constexpr std::array<PdoLayout, 3> kCyclicTorquePdos = {{
    {false, 1, 1, {{{0x6040, 0, 16, "controlword"}, {0x6071, 0, 16, "target torque"}}}, 2, "RPDO1"},
    {true, 1, 1, {{{0x6041, 0, 16, "statusword"}, {0x6064, 0, 32, "position actual"}, {0x6077, 0, 16, "torque actual"}}}, 3,
     "TPDO1"},
    {true, 2, 1, {{{0x606C, 0, 32, "velocity actual"}}}, 1, "TPDO2"},
}};
inline constexpr const PdoLayout& kCommandPdo = kCyclicTorquePdos[0];
inline constexpr const PdoLayout& kStatusPdo = kCyclicTorquePdos[1];
inline constexpr const PdoLayout& kVelocityPdo = kCyclicTorquePdos[2];

static_assert(kCommandPdo.bytes() == 4 && kStatusPdo.bytes() == 8 && kVelocityPdo.bytes() == 4);
static_assert(kCommandPdo.offset_of(0x6040) == 0 && kCommandPdo.offset_of(0x6071) == 2);
static_assert(kStatusPdo.offset_of(0x6041) == 0 && kStatusPdo.offset_of(0x6064) == 2 && kStatusPdo.offset_of(0x6077) == 6);
static_assert(kVelocityPdo.offset_of(0x606C) == 0);

/// The PDOs a drive offers that the layout does not use, switched off at bring-up: RPDO2-4, TPDO3-4.
inline constexpr std::array<PdoLayout, 5> kUnusedPdos = {{
    {false, 2, 1, {}, 0, "RPDO2"},
    {false, 3, 1, {}, 0, "RPDO3"},
    {false, 4, 1, {}, 0, "RPDO4"},
    {true, 3, 1, {}, 0, "TPDO3"},
    {true, 4, 1, {}, 0, "TPDO4"},
}};

}  // namespace backdrive::hal::canopen
