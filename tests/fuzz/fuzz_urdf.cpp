// libFuzzer target: any byte string given to the URDF reader either builds a Model whose dynamics are finite at
// its neutral configuration, or is rejected with legstiff::Error or std::invalid_argument (a clear message). A
// crash, a sanitizer report, another exception type or a NaN in M is a finding.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "legstiff/data.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/urdf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(bytes), size);
  for (auto base : {legstiff::FloatingBase::Spatial, legstiff::FloatingBase::Fixed}) {
    try {
      const legstiff::Model model = legstiff::model_from_urdf_string(xml, base);
      legstiff::Data data(model);
      const legstiff::VectorX q = model.neutral(), v = legstiff::VectorX::Zero(model.nv());
      legstiff::compute_all_terms(model, data, q, v);
      if (!data.M.allFinite() || !data.nle.allFinite()) {
        std::fprintf(stderr, "accepted URDF gives non-finite M or h\n");
        std::abort();
      }
    } catch (const legstiff::Error&) {
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
