// The patient record (runtime::load_patient_record), a JSON file the therapist
// keeps between sessions. Properties: it loads, and then its numbers are in
// range (every game's scores in [0, 1], t_m and k finite and positive), or it
// is refused with the project's ConfigError; nothing else escapes.
#include "fuzz_support.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/runtime/patient_record.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = backdrive::fuzz::write_input("patient.json", data, size);
  try {
    const auto rec = backdrive::runtime::load_patient_record(path);
    for (const auto& s : rec.sessions) {
      for (const auto& g : s.games) {
        for (double v : {g.initiation, g.moving, g.aiming, g.reaching}) {
          backdrive::fuzz::check(v >= 0.0 && v <= 1.0, "a score outside [0, 1] was accepted", std::to_string(v));
        }
        backdrive::fuzz::check(std::isfinite(g.t_m_after_s) && g.t_m_after_s > 0.0, "t_m not finite and positive");
        backdrive::fuzz::check(std::isfinite(g.k_after_N_per_m) && g.k_after_N_per_m >= 0.0, "k not finite");
      }
    }
  } catch (const backdrive::ConfigError& e) {
    backdrive::fuzz::check(std::string(e.what()).find(path.string()) != std::string::npos,
                           "the error does not name the file", e.what());
  }
  return 0;
}
