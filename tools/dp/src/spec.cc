// Spec parsing: JSON -> structs, unknown keys rejected, every number may carry a "why".
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "stride/dp/spec.h"
#include "stride/drivers/json_reader.h"

namespace stride::dp {

using nlohmann::json;

double ModelSpec::discount(double dt_s) const { return std::pow(0.5, dt_s / discount_half_life_s); }

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

namespace {

namespace jr = stride::jsonr;
using jr::fail;

// A JSON object whose keys must all be consumed (typos are errors; "why" and
// "comment" are the reasons). Every number, string or boolean may also be given
// as {"value": x, "why": "..."}.
class Obj {
 public:
  Obj(const json& j, std::string ptr) : o_(j, std::move(ptr), {"why", "comment"}) {}
  ~Obj() noexcept(false) {
    if (std::uncaught_exceptions() > 0) return;
    o_.done();
  }
  Obj(const Obj&) = delete;
  Obj& operator=(const Obj&) = delete;
  bool has(const std::string& k) const { return o_.has(k); }
  const json& raw(const std::string& k) { return o_.at(k); }
  std::string ptr(const std::string& k) const { return o_.ptr(k); }
  const std::string where() const { return o_.ptr(); }
  double num(const std::string& k, double def) {
    std::string p;
    const json* v = scalar(k, p);
    return v == nullptr ? def : jr::number_at(*v, p);
  }
  int integer(const std::string& k, int def) {
    std::string p;
    const json* v = scalar(k, p);
    if (v == nullptr) return def;
    const double d = jr::number_at(*v, p, -2147483648.0, 2147483647.0);
    if (d != std::floor(d)) fail(p, "expected an integer");
    return static_cast<int>(d);
  }
  std::string str(const std::string& k, const std::string& def) {
    std::string p;
    const json* v = scalar(k, p);
    return v == nullptr ? def : jr::text_at(*v, p);
  }
  bool boolean(const std::string& k, bool def) {
    std::string p;
    const json* v = scalar(k, p);
    return v == nullptr ? def : jr::boolean_at(*v, p);
  }
  AxisSpec axis(const std::string& k, AxisSpec def = {}) {
    if (!has(k)) {
      if (def.n == 0) fail(ptr(k), "missing axis \"" + k + "\" ({\"min\": a, \"max\": b, \"n\": k})");
      return def;
    }
    Obj a(raw(k), ptr(k));
    AxisSpec r{a.num("min", NAN), a.num("max", NAN), a.integer("n", 0)};
    if (!std::isfinite(r.min) || !std::isfinite(r.max) || !(r.max > r.min) || r.n < 2)
      fail(ptr(k), "needs finite min < max and n >= 2");
    return r;
  }
  Obj sub(const std::string& k) { return has(k) ? Obj(raw(k), ptr(k)) : Obj(empty(), ptr(k)); }

 private:
  // The value at k (or inside its {"value": ...}), its pointer in p; nullptr when absent.
  const json* scalar(const std::string& k, std::string& p) {
    const json* v = o_.find(k);
    p = ptr(k);
    if (v == nullptr || !v->is_object()) return v;
    jr::check_keys(*v, p, {"value", "why", "comment"});
    if (!v->contains("value")) fail(p, "expected a value or {\"value\": ..., \"why\": \"...\"}");
    p += "/value";
    return &(*v)["value"];
  }
  static const json& empty() {
    static const json e = json::object();
    return e;
  }
  jr::Object o_;
};

void parse_model(Obj o, ModelSpec* m) {
  m->mass_kg = o.num("mass_kg", m->mass_kg);
  m->gravity_mps2 = o.num("gravity_mps2", m->gravity_mps2);
  m->lipm_height_m = o.num("lipm_height_m", m->lipm_height_m);
  m->discount_half_life_s = o.num("discount_half_life_s", m->discount_half_life_s);
}

void parse_num(Obj o, NumericsSpec* n) {
  n->dt_s = o.num("dt_s", n->dt_s);
  n->n_controls = o.integer("n_controls", n->n_controls);
  n->refine_iterations = o.integer("refine_iterations", n->refine_iterations);
  n->fall_value = o.num("fall_value", n->fall_value);
  if (!(n->dt_s > 0) || n->n_controls < 2 || n->refine_iterations < 0)
    fail(o.where(), "bad numerics (dt_s > 0, n_controls >= 2, refine_iterations >= 0)");
}

void parse_fit(Obj o, FitSpec* f) {
  f->enabled = o.boolean("enabled", f->enabled);
  const std::string v = o.str("vertex", "grid_min");
  if (v == "grid_min")
    f->vertex = FitVertex::kGridMin;
  else if (v == "three_point")
    f->vertex = FitVertex::kThreePoint;
  else
    fail(o.ptr("vertex"), "grid_min or three_point");
  f->min_curvature = o.num("min_curvature", f->min_curvature);
}

json axis_json(const AxisSpec& a) { return json{{"min", a.min}, {"max", a.max}, {"n", a.n}}; }
json model_json(const ModelSpec& m) {
  return json{{"mass_kg", m.mass_kg},
              {"gravity_mps2", m.gravity_mps2},
              {"lipm_height_m", m.lipm_height_m},
              {"discount_half_life_s", m.discount_half_life_s}};
}
json num_json(const NumericsSpec& n) {
  return json{{"dt_s", n.dt_s},
              {"n_controls", n.n_controls},
              {"refine_iterations", n.refine_iterations},
              {"fall_value", n.fall_value}};
}
json fit_json(const FitSpec& f) {
  return json{{"enabled", f.enabled},
              {"vertex", f.vertex == FitVertex::kGridMin ? "grid_min" : "three_point"},
              {"min_curvature", f.min_curvature}};
}

}  // namespace

namespace {

Spec read_spec(const json& j) {
  Spec s;
  json canon;
  {
    Obj o(j, "");
    const std::string kind = o.str("kind", "");
    const std::string name = o.str("name", "");
    if (name.empty()) fail("/name", "missing or empty \"name\"");
    if (kind == "stance") {
      s.kind = Spec::Kind::kStance;
      StanceSpec& t = s.stance;
      t.name = name;
      const std::string plane = o.str("plane", "");
      if (plane == "sagittal")
        t.plane = StanceSpec::Plane::kSagittal;
      else if (plane == "coronal")
        t.plane = StanceSpec::Plane::kCoronal;
      else
        fail("/plane", "sagittal or coronal");
      parse_model(o.sub("model"), &t.model);
      parse_num(o.sub("numerics"), &t.num);
      {
        Obj g = o.sub("grid");
        t.c_m = g.axis("c_m");
        t.cdot_mps = g.axis("cdot_mps");
        t.t_td_s = g.axis("t_td_s");
        t.p_td_m = g.axis("p_td_m");
        t.t_t_s = g.axis("t_t_s");
      }
      {
        Obj c = o.sub("cost");
        t.w_tau = c.num("w_tau", t.w_tau);
        t.w_pos = c.num("w_pos", t.w_pos);
        t.pos_ref_m = c.num("pos_ref_m", t.pos_ref_m);
        t.w_vel = c.num("w_vel", t.w_vel);
        t.vel_ref_mps = c.num("vel_ref_mps", t.vel_ref_mps);
        t.w_reach = c.num("w_reach", t.w_reach);
        t.w_reach_td = c.num("w_reach_td", t.w_reach_td);
        if (t.w_reach < 0.0 || t.w_reach_td < 0.0) fail("/cost", "w_reach, w_reach_td >= 0");
      }
      {
        Obj l = o.sub("limits");
        t.cop_max_m = l.num("cop_max_m", t.cop_max_m);
        t.ds_cop_max_m = l.num("ds_cop_max_m", t.ds_cop_max_m);
        t.reach_m = l.num("reach_m", t.reach_m);
      }
      {
        Obj tr = o.sub("transitions");
        t.nominal_ds_s = tr.num("nominal_ds_s", t.nominal_ds_s);
        t.nominal_ss_s = tr.num("nominal_ss_s", t.nominal_ss_s);
        t.td_weight = tr.num("td_weight", t.td_weight);
        t.td_min_m = tr.num("td_min_m", t.td_min_m);
      }
      if (o.has("v_des_mps")) {
        Obj v(o.raw("v_des_mps"), "/v_des_mps");
        const json& vals = v.raw("values");
        if (!vals.is_array() || vals.empty())
          fail("/v_des_mps/values", "expected a non-empty array of numbers");
        for (std::size_t i = 0; i < vals.size(); ++i)
          t.v_des_mps.push_back(jr::number_at(vals[i], "/v_des_mps/values/" + std::to_string(i)));
      }
      {
        Obj st = o.sub("storage");
        t.store_every_t = st.integer("store_every_t", 1);
        t.store_every_p = st.integer("store_every_p", 1);
      }
      parse_fit(o.sub("fit"), &t.fit);
      canon = json{
          {"kind", "stance"},
          {"plane", plane},
          {"name", name},
          {"model", model_json(t.model)},
          {"numerics", num_json(t.num)},
          {"grid",
           {{"c_m", axis_json(t.c_m)},
            {"cdot_mps", axis_json(t.cdot_mps)},
            {"t_td_s", axis_json(t.t_td_s)},
            {"p_td_m", axis_json(t.p_td_m)},
            {"t_t_s", axis_json(t.t_t_s)}}},
          {"cost",
           {{"w_tau", t.w_tau},
            {"w_pos", t.w_pos},
            {"pos_ref_m", t.pos_ref_m},
            {"w_vel", t.w_vel},
            {"vel_ref_mps", t.vel_ref_mps},
            {"w_reach", t.w_reach},
            {"w_reach_td", t.w_reach_td}}},
          {"limits", {{"cop_max_m", t.cop_max_m}, {"ds_cop_max_m", t.ds_cop_max_m}, {"reach_m", t.reach_m}}},
          {"transitions",
           {{"nominal_ds_s", t.nominal_ds_s},
            {"nominal_ss_s", t.nominal_ss_s},
            {"td_weight", t.td_weight},
            {"td_min_m", t.td_min_m}}},
          {"v_des_mps", t.v_des_mps},
          {"storage", {{"store_every_t", t.store_every_t}, {"store_every_p", t.store_every_p}}},
          {"fit", fit_json(t.fit)}};
    } else if (kind == "swing") {
      s.kind = Spec::Kind::kSwing;
      SwingSpec& t = s.swing;
      t.name = name;
      const std::string ax = o.str("axis", "");
      if (ax == "x")
        t.axis = SwingSpec::Axis::kX;
      else if (ax == "y")
        t.axis = SwingSpec::Axis::kY;
      else if (ax == "z")
        t.axis = SwingSpec::Axis::kZ;
      else
        fail("/axis", "x, y or z");
      parse_model(o.sub("model"), &t.model);
      parse_num(o.sub("numerics"), &t.num);
      {
        Obj g = o.sub("grid");
        t.e_m = g.axis("e_m");
        t.edot_mps = g.axis("edot_mps");
        t.t_td_s = g.axis("t_td_s");
      }
      {
        Obj c = o.sub("cost");
        t.w_acc = c.num("w_acc", t.w_acc);
        t.w_pos = c.num("w_pos", t.w_pos);
        t.pos_ref_m = c.num("pos_ref_m", t.pos_ref_m);
        t.w_touchdown_vel = c.num("w_touchdown_vel", t.w_touchdown_vel);
        if (t.w_touchdown_vel < 0.0) fail("/cost/w_touchdown_vel", ">= 0");
      }
      {
        Obj l = o.sub("limits");
        t.acc_max_mps2 = l.num("acc_max_mps2", t.acc_max_mps2);
        t.analytic_below_s = l.num("analytic_below_s", t.analytic_below_s);
      }
      t.residual_lq = o.boolean("residual_lq", t.residual_lq);
      {
        Obj st = o.sub("storage");
        t.store_every_t = st.integer("store_every_t", 1);
      }
      t.fit.enabled = t.axis != SwingSpec::Axis::kZ;
      parse_fit(o.sub("fit"), &t.fit);
      canon = json{
          {"kind", "swing"},
          {"axis", ax},
          {"name", name},
          {"model", model_json(t.model)},
          {"numerics", num_json(t.num)},
          {"grid",
           {{"e_m", axis_json(t.e_m)}, {"edot_mps", axis_json(t.edot_mps)}, {"t_td_s", axis_json(t.t_td_s)}}},
          {"cost",
           {{"w_acc", t.w_acc},
            {"w_pos", t.w_pos},
            {"pos_ref_m", t.pos_ref_m},
            {"w_touchdown_vel", t.w_touchdown_vel}}},
          {"limits", {{"acc_max_mps2", t.acc_max_mps2}, {"analytic_below_s", t.analytic_below_s}}},
          {"residual_lq", t.residual_lq},
          {"storage", {{"store_every_t", t.store_every_t}}},
          {"fit", fit_json(t.fit)}};
    } else if (kind == "stand") {
      s.kind = Spec::Kind::kStand;
      StandSpec& t = s.stand;
      t.name = name;
      const std::string ax = o.str("axis", "");
      if (ax == "x")
        t.axis = StandSpec::Axis::kX;
      else if (ax == "y")
        t.axis = StandSpec::Axis::kY;
      else
        fail("/axis", "x or y");
      parse_model(o.sub("model"), &t.model);
      parse_num(o.sub("numerics"), &t.num);
      {
        Obj g = o.sub("grid");
        t.c_m = g.axis("c_m");
        t.cdot_mps = g.axis("cdot_mps");
      }
      {
        Obj c = o.sub("cost");
        t.w_tau = c.num("w_tau", t.w_tau);
        t.w_pos = c.num("w_pos", t.w_pos);
        t.w_vel = c.num("w_vel", t.w_vel);
      }
      {
        Obj l = o.sub("limits");
        t.cop_max_m = l.num("cop_max_m", t.cop_max_m);
      }
      canon = json{{"kind", "stand"},
                   {"axis", ax},
                   {"name", name},
                   {"model", model_json(t.model)},
                   {"numerics", num_json(t.num)},
                   {"grid", {{"c_m", axis_json(t.c_m)}, {"cdot_mps", axis_json(t.cdot_mps)}}},
                   {"cost", {{"w_tau", t.w_tau}, {"w_pos", t.w_pos}, {"w_vel", t.w_vel}}},
                   {"limits", {{"cop_max_m", t.cop_max_m}}}};
    } else {
      fail("/kind", "stance, swing or stand");
    }
  }
  s.canonical_json = canon.dump();
  s.hash = fnv1a64(s.canonical_json.data(), s.canonical_json.size());
  return s;
}

// Errors as "<origin>:<line>:<column>: <json pointer>: <what>".
Spec parse_spec_from(const std::string& text, const std::string& origin) {
  json j;
  std::string error;
  if (!jr::parse_text(text, origin, j, &error)) throw std::runtime_error(error);
  try {
    return read_spec(j);
  } catch (const jr::FieldError& fe) {
    throw std::runtime_error(jr::format(text, origin, fe));
  }
}

}  // namespace

Spec parse_spec(const std::string& text) { return parse_spec_from(text, "spec"); }

Spec load_spec_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("spec: cannot open " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_spec_from(ss.str(), path);
}

}  // namespace stride::dp
