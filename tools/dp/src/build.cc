// build_spec: everything one spec file produces, named and decimated for storage.
#include <cstdio>
#include <stdexcept>

#include "stride/dp/solver.h"

namespace stride::dp {

std::string SolveReport::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %s after %d %s, max|dV| %.2e, %.2f s, %.3g backups",
                method == Method::kFast ? "fast" : "random-action", converged ? "converged" : "NOT converged",
                iterations, method == Method::kFast ? "outer iterations" : "sweeps", residual, wall_s,
                static_cast<double>(backups));
  return buf;
}

std::vector<OwnedTable> build_spec(const Spec& spec, const SolverOptions& opt,
                                   std::vector<SolveReport>* reports) {
  std::vector<OwnedTable> out;
  auto add_report = [&](const SolveReport& r) {
    if (reports) reports->push_back(r);
  };
  if (spec.kind == Spec::Kind::kStance) {
    const StanceSpec& s = spec.stance;
    std::vector<double> vrefs = s.v_des_mps;
    const bool sag = s.plane == StanceSpec::Plane::kSagittal;
    if (vrefs.empty()) vrefs.push_back(s.vel_ref_mps);
    std::vector<StanceResult> results = solve_stance_set(s, vrefs, opt);
    for (std::size_t vi = 0; vi < vrefs.size(); ++vi) {
      const double v = vrefs[vi];
      StanceResult& r = results[vi];
      add_report(r.report);
      char suffix[32] = "";
      if (sag && !s.v_des_mps.empty()) std::snprintf(suffix, sizeof suffix, "_v%.2f", v);
      OwnedTable single = decimate(r.single, 2, s.store_every_t);
      OwnedTable dbl = r.dbl;
      single.name = s.name + "_single" + suffix;
      dbl.name = s.name + "_double" + suffix;
      single.spec_hash = dbl.spec_hash = spec.hash;
      if (s.fit.enabled) {
        OwnedTable fit = fit_stance(single, s.fit);  // fitted on the full p_td grid
        fit.name = s.name + "_fit" + suffix;
        fit.spec_hash = spec.hash;
        out.push_back(std::move(decimate(single, 3, s.store_every_p)));
        out.back().name = single.name;
        out.push_back(std::move(dbl));
        out.push_back(std::move(fit));
      } else {
        out.push_back(decimate(single, 3, s.store_every_p));
        out.push_back(std::move(dbl));
      }
    }
  } else if (spec.kind == Spec::Kind::kSwing) {
    const SwingSpec& s = spec.swing;
    SolveReport rep;
    OwnedTable t = decimate(solve_swing(s, opt, &rep), 2, s.store_every_t);
    add_report(rep);
    t.name = s.name;
    t.spec_hash = spec.hash;
    if (s.fit.enabled && s.axis != SwingSpec::Axis::kZ) {
      OwnedTable f = fit_swing(t, s.fit);
      f.name = s.name + "_fit";
      f.spec_hash = spec.hash;
      out.push_back(std::move(t));
      out.push_back(std::move(f));
    } else {
      out.push_back(std::move(t));
    }
  } else {
    const StandSpec& s = spec.stand;
    SolveReport rep;
    OwnedTable t = solve_stand(s, opt, &rep);
    add_report(rep);
    t.name = s.name;
    t.spec_hash = spec.hash;
    out.push_back(std::move(t));
  }
  for (const auto& t : out) {
    if (t.name.size() >= 40) throw std::runtime_error("table name too long: " + t.name);
  }
  return out;
}

}  // namespace stride::dp
