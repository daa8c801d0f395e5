// Identification with Ceres:
//   sysid/manus_tables_004   the MIT-MANUS inertia fit to paper 004's Tables I and III
//                            (backdrive-sysid manus-tables: both P2 choices)
// The log-based identification of issue 10 (a 60 s excitation log, target
// <= 2 s) is benchmarked here once it exists.
#include "bench_registry.hpp"

#include "backdrive/identification/manus_tables.hpp"

namespace backdrive::bench {
namespace {

void manus_tables(benchmark::State& st) {
  namespace sysid = backdrive::identification;
  const robots::FiveBar geometry = sysid::manus_geometry();
  const sysid::IdentificationOptions opt;
  bool ok = true;
  for (auto _ : st) {
    const auto r = sysid::identify_manus(geometry, opt);
    ok = ok && r.chosen().ok;
    benchmark::DoNotOptimize(r);
  }
  if (!ok) st.SkipWithError("the fit did not converge");
}

const Registrar sysid_benches([] {
  benchmark::RegisterBenchmark("sysid/manus_tables_004", manus_tables)->Unit(benchmark::kMillisecond)->UseRealTime();
});

}  // namespace
}  // namespace backdrive::bench
