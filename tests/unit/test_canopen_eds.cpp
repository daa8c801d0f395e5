// tools/backdrive-simdrive.eds, the simulated drive's object dictionary as a
// CiA 306 electronic data sheet, against the dictionary SimDrive builds: the
// same objects and sub-indices both ways, each with the same access, size and
// power-on value ($NODEID resolved), and the EDS's own bookkeeping consistent
// (the object lists, SubNumber, the PDO counts), PDOMapping set exactly on
// the objects the drive maps. A drive that changes without
// its EDS, or an EDS edited on its own, fails here.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/sim_drive.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <string>

namespace {

using namespace backdrive::hal;
using Ini = std::map<std::string, std::map<std::string, std::string>>;

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

Ini read_ini(const std::string& path) {
  Ini ini;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::string section;
  for (std::string line; std::getline(in, line);) {
    line = trim(line);
    if (line.empty() || line[0] == ';') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = upper(line.substr(1, line.size() - 2));
      EXPECT_EQ(ini.count(section), 0U) << "section [" << section << "] twice";
      ini[section];
      continue;
    }
    const auto eq = line.find('=');
    EXPECT_NE(eq, std::string::npos) << "not key=value: " << line;
    if (eq == std::string::npos) continue;
    ini[section][upper(trim(line.substr(0, eq)))] = trim(line.substr(eq + 1));
  }
  return ini;
}

// CiA 306 numbers: decimal, 0x hex, or $NODEID+n.
std::uint32_t number(const std::string& text, int node) {
  std::string t = upper(text);
  std::uint32_t base = 0;
  if (t.rfind("$NODEID+", 0) == 0) {
    base = static_cast<std::uint32_t>(node);
    t = t.substr(8);
  }
  return base + static_cast<std::uint32_t>(std::stoul(t, nullptr, 0));
}

int data_type_size(std::uint32_t type) {
  switch (type) {
    case 0x0002: case 0x0005: return 1;  // INTEGER8, UNSIGNED8
    case 0x0003: case 0x0006: return 2;  // INTEGER16, UNSIGNED16
    case 0x0004: case 0x0007: return 4;  // INTEGER32, UNSIGNED32
    default: return -1;
  }
}

char hex_digit(unsigned v) { return "0123456789ABCDEF"[v & 0xF]; }
std::string index_name(std::uint16_t index) {
  return {hex_digit(index >> 12), hex_digit(index >> 8), hex_digit(index >> 4), hex_digit(index)};
}

TEST(SimDriveEds, DescribesExactlyTheSimulatedDrivesDictionary) {
  constexpr int kNode = 5;
  const Ini eds = read_ini(std::string(BACKDRIVE_SOURCE_DIR) + "/tools/backdrive-simdrive.eds");
  ASSERT_TRUE(eds.count("FILEINFO") && eds.count("DEVICEINFO")) << "not an EDS";
  EXPECT_EQ(eds.at("FILEINFO").at("EDSVERSION"), "4.0");

  can::LoopbackBus bus;
  canopen::SimDrive drive(bus.connect(), canopen::SimDriveOptions{kNode, 100, 0xBD});
  auto& od = drive.dictionary();
  ASSERT_GT(od.size(), 20U);

  // the dictionary -> the EDS
  std::set<std::string> seen;  // the EDS sections the dictionary accounts for
  for (std::size_t i = 0; i < od.size(); ++i) {
    const canopen::ObjectEntry& e = od.entry(i);
    const std::string top = index_name(e.index);
    ASSERT_TRUE(eds.count(top)) << "object " << top << "h is not in the EDS";
    seen.insert(top);
    const auto& object = eds.at(top);
    const bool is_var = number(object.at("OBJECTTYPE"), kNode) == 0x7;
    std::string name = top;
    if (!is_var) name = top + "SUB" + std::string(1, hex_digit(e.subindex));
    if (e.subindex > 15) name = top + "SUB" + std::string(1, hex_digit(e.subindex >> 4)) + hex_digit(e.subindex);
    ASSERT_TRUE(is_var ? e.subindex == 0 : eds.count(name) == 1U) << top << "h:" << int(e.subindex) << " not in the EDS";
    seen.insert(name);
    const auto& var = eds.at(name);
    SCOPED_TRACE("[" + name + "] " + var.at("PARAMETERNAME"));
    EXPECT_EQ(number(var.at("OBJECTTYPE"), kNode), 0x7U);
    EXPECT_TRUE(e.readable);
    if (e.is_bytes()) {  // a VISIBLE_STRING (1008h, 1009h), read by a segmented upload
      EXPECT_EQ(number(var.at("DATATYPE"), kNode), 0x0009U);
      EXPECT_EQ(var.at("ACCESSTYPE"), e.writable ? "rw" : "const");
      EXPECT_EQ(var.at("DEFAULTVALUE"), std::string(reinterpret_cast<const char*>(e.bytes), e.size));
      continue;
    }
    EXPECT_EQ(data_type_size(number(var.at("DATATYPE"), kNode)), e.size);
    EXPECT_EQ(var.at("ACCESSTYPE"), e.writable ? "rw" : "ro");
    EXPECT_EQ(number(var.at("DEFAULTVALUE"), kNode), e.value) << "the power-on value";
    const bool mappable = canopen::SimDrive::mappable(true, e.index, e.subindex) ||
                          canopen::SimDrive::mappable(false, e.index, e.subindex);
    EXPECT_EQ(var.at("PDOMAPPING"), mappable ? "1" : "0") << "PDOMapping is what the drive maps";
  }

  // the EDS -> the dictionary: no object or sub-index the drive does not have
  std::set<std::string> listed, mandatory;
  for (const char* list : {"MANDATORYOBJECTS", "OPTIONALOBJECTS", "MANUFACTUREROBJECTS"}) {
    ASSERT_TRUE(eds.count(list)) << list;
    const auto& l = eds.at(list);
    const int n = static_cast<int>(number(l.at("SUPPORTEDOBJECTS"), kNode));
    EXPECT_EQ(static_cast<int>(l.size()) - 1, n) << list << ": SupportedObjects";
    for (int k = 1; k <= n; ++k) {
      const std::string idx = index_name(static_cast<std::uint16_t>(number(l.at(std::to_string(k)), kNode)));
      EXPECT_TRUE(listed.insert(idx).second) << idx << "h listed twice";
      if (std::string(list) == "MANDATORYOBJECTS") mandatory.insert(idx);
    }
  }
  EXPECT_EQ(mandatory, (std::set<std::string>{"1000", "1001", "1018"})) << "CiA 301's mandatory objects";
  int rx_pdo = 0, tx_pdo = 0;
  for (const auto& [section, keys] : eds) {
    const bool object = section.size() >= 4 && std::isxdigit(static_cast<unsigned char>(section[0])) &&
                        section.find_first_not_of("0123456789ABCDEF") >= 4;
    if (!object) continue;
    EXPECT_TRUE(seen.count(section)) << "[" << section << "] is in the EDS but not in the drive";
    if (section.size() == 4) {
      EXPECT_TRUE(listed.count(section)) << section << "h is not in an object list";
      if (number(keys.at("OBJECTTYPE"), kNode) != 0x7) {
        int subs = 0;
        for (const auto& [s2, k2] : eds) subs += s2.rfind(section + "SUB", 0) == 0 ? 1 : 0;
        EXPECT_EQ(static_cast<int>(number(keys.at("SUBNUMBER"), kNode)), subs) << section << ": SubNumber";
      }
      const unsigned idx = std::stoul(section, nullptr, 16);
      rx_pdo += (idx >= 0x1400 && idx < 0x1600) ? 1 : 0;
      tx_pdo += (idx >= 0x1800 && idx < 0x1A00) ? 1 : 0;
    }
  }
  EXPECT_EQ(static_cast<int>(listed.size()), static_cast<int>(std::count_if(seen.begin(), seen.end(), [](const auto& s) {
              return s.size() == 4;
            })));
  EXPECT_EQ(static_cast<int>(number(eds.at("DEVICEINFO").at("NROFRXPDO"), kNode)), rx_pdo);
  EXPECT_EQ(static_cast<int>(number(eds.at("DEVICEINFO").at("NROFTXPDO"), kNode)), tx_pdo);
}

}  // namespace
