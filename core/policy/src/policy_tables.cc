#include "stride/core/policy/policy_tables.h"

#include <cmath>

#include "stride/core/tables/blob.h"

namespace stride::core::policy {

namespace {
using tables::Subsystem;

int sagittal_slot(PolicyTables* w, float v_des, bool* full) {
  for (int i = 0; i < w->num_sagittal; ++i) {
    const tables::TableView& any = w->sagittal[i].single.rank ? w->sagittal[i].single
                                   : w->sagittal[i].dbl.rank  ? w->sagittal[i].dbl
                                                              : w->sagittal[i].fit;
    if (std::fabs(any.v_des_mps - v_des) < 1e-4f) return i;
  }
  if (w->num_sagittal >= kMaxSagittalTables) {
    *full = true;
    return -1;
  }
  return w->num_sagittal++;
}

float set_v_des(const SagittalSet& s) {
  return s.single.rank ? s.single.v_des_mps : (s.dbl.rank ? s.dbl.v_des_mps : s.fit.v_des_mps);
}
// A validated table into its slot of *walking or *standing (by its Subsystem).
void place(const tables::TableView& v, PolicyTables* walking, StandingTables* standing, bool* overflow) {
  switch (v.subsystem) {
    case Subsystem::kSagittalSingle:
    case Subsystem::kSagittalDouble:
    case Subsystem::kFitSagittal: {
      const int k = sagittal_slot(walking, v.v_des_mps, overflow);
      if (k < 0) break;
      SagittalSet& set = walking->sagittal[k];
      if (v.subsystem == Subsystem::kSagittalSingle)
        set.single = v;
      else if (v.subsystem == Subsystem::kSagittalDouble)
        set.dbl = v;
      else
        set.fit = v;
      break;
    }
    case Subsystem::kCoronalSingle:
      walking->coronal_single = v;
      break;
    case Subsystem::kCoronalDouble:
      walking->coronal_double = v;
      break;
    case Subsystem::kFitCoronal:
      walking->coronal_fit = v;
      break;
    case Subsystem::kSwingX:
      walking->swing_x = v;
      break;
    case Subsystem::kSwingY:
      walking->swing_y = v;
      break;
    case Subsystem::kSwingZ:
      walking->swing_z = v;
      break;
    case Subsystem::kFitSwingX:
      walking->swing_x_fit = v;
      break;
    case Subsystem::kFitSwingY:
      walking->swing_y_fit = v;
      break;
    case Subsystem::kStandX:
      standing->stand_x = v;
      break;
    case Subsystem::kStandY:
      standing->stand_y = v;
      break;
    default:
      break;
  }
}

// The sagittal sets by ascending v_des (insertion sort, at most kMaxSagittalTables).
void sort_by_v_des(PolicyTables* w) {
  for (int i = 1; i < w->num_sagittal; ++i)
    for (int j = i; j > 0 && set_v_des(w->sagittal[j]) < set_v_des(w->sagittal[j - 1]); --j) {
      const SagittalSet t = w->sagittal[j];
      w->sagittal[j] = w->sagittal[j - 1];
      w->sagittal[j - 1] = t;
    }
}

bool walking_complete(const PolicyTables& w) {
  bool complete = w.num_sagittal > 0;
  for (int i = 0; i < w.num_sagittal; ++i) {
    const SagittalSet& s = w.sagittal[i];
    complete = complete && s.single.rank == 4 && s.dbl.rank == 3 && s.fit.rank == 3;
  }
  return complete && w.coronal_single.rank == 4 && w.coronal_double.rank == 3 && w.coronal_fit.rank == 3 &&
         w.swing_x.rank == 3 && w.swing_y.rank == 3 && w.swing_z.rank == 3 && w.swing_x_fit.rank == 2 &&
         w.swing_y_fit.rank == 2;
}

}  // namespace

Status assemble_policy_tables(std::span<const stride::tables::EmbeddedBlob> blobs, PolicyTables* walking,
                              StandingTables* standing, AssemblyReport* report) noexcept {
  if (walking == nullptr || standing == nullptr) return Status::kInvalidArgument;
  // (Assigning from a local: GCC 12 ICEs on `*walking = PolicyTables{}`.)
  const PolicyTables empty_walking;
  const StandingTables empty_standing;
  *walking = empty_walking;
  *standing = empty_standing;
  AssemblyReport rep;
  bool overflow = false;
  for (std::size_t i = 0; i < blobs.size(); ++i) {
    tables::TableView v{};
    const Status s = tables::load_any_table(blobs[i].data, static_cast<std::size_t>(blobs[i].size), &v);
    if (s != Status::kOk) {
      ++rep.blobs_rejected;
      if (rep.first_error == Status::kOk) {
        rep.first_error = s;
        rep.first_error_index = static_cast<int>(i);
      }
      continue;
    }
    ++rep.blobs_loaded;
    place(v, walking, standing, &overflow);
  }
  sort_by_v_des(walking);
  rep.walking_complete = walking_complete(*walking);
  rep.standing_complete = standing->stand_x.rank == 2 && standing->stand_y.rank == 2;
  if (report != nullptr) *report = rep;
  if (rep.first_error != Status::kOk) return rep.first_error;
  if (overflow) return Status::kBadSize;
  return rep.walking_complete ? Status::kOk : Status::kNotReady;
}

}  // namespace stride::core::policy
