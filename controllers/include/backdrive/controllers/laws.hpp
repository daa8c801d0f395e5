#pragma once
// The one list of interaction laws. Each entry is a tag declared beside its
// law (kName, kDescription, Type<M>); the factory, the controller section's
// loader, the tools' --help and the tests all read this list. A new law adds
// its tag here and nowhere else.

#include "backdrive/controllers/channel.hpp"
#include "backdrive/controllers/force_feedback_impedance.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"
#include "backdrive/controllers/natural_admittance.hpp"
#include "backdrive/controllers/simple_impedance.hpp"

#include <string>
#include <tuple>
#include <vector>

namespace backdrive::controllers {

using Laws = std::tuple<SimpleImpedanceLaw, JointImpedanceLaw, ForceFeedbackLaw, NaturalAdmittanceLaw, ChannelLaw, MicLaw>;

struct LawInfo {
  const char* name;
  const char* description;
};

/// Every law's name and description, in table order.
inline std::vector<LawInfo> law_table() {
  std::vector<LawInfo> out;
  std::apply([&](auto... tag) { (out.push_back({decltype(tag)::kName, decltype(tag)::kDescription}), ...); }, Laws{});
  return out;
}

inline std::vector<std::string> law_names() {
  std::vector<std::string> out;
  for (const auto& l : law_table()) out.emplace_back(l.name);
  return out;
}

/// "simple, joint, ..." for messages and --help.
inline std::string law_name_list() {
  std::string s;
  for (const auto& l : law_table()) s += (s.empty() ? "" : ", ") + std::string(l.name);
  return s;
}

/// Calls f(tag) for the table entry named `name`; false when there is none.
template <class F>
bool visit_law(const std::string& name, F&& f) {
  bool found = false;
  std::apply([&](auto... tag) { ((name == decltype(tag)::kName ? (f(tag), found = true) : false), ...); }, Laws{});
  return found;
}

}  // namespace backdrive::controllers
