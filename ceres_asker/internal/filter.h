// The filter of Fletcher & Leyffer (2002) as ASKER uses it (paper Alg. 1).
//
// A filter is a set of (f, h) pairs. A point is acceptable when no pair
// dominates it, i.e. there is no entry e with f ≥ f_e and h ≥ h_e. Entries
// are stored already shifted by the margin α: a point (f, h) enters as
// (f − α h, (1 − α) h), so a new point must improve f or h by a little more
// than nothing to be acceptable against it. This is what drives h to 0.
//
// Each iteration adds the current point as a temporary entry, asks whether
// the trial point is acceptable, and afterwards keeps the entry for good if
// the new point did not lower f (so the method may never come back to that
// region), or drops it if f went down:
//
//   Filter filter(1e-4);
//   filter.AddTemporary(f_t, h_t);
//   if (filter.IsAcceptable(f_trial, h_trial)) { ... }
//   if (f_new < f_t) filter.DropTemporary(); else filter.KeepTemporary();
//
// No Ceres dependency: a value type with its own tests.
#ifndef CERES_ASKER_INTERNAL_FILTER_H_
#define CERES_ASKER_INTERNAL_FILTER_H_

#include <vector>

namespace ceres_asker {
namespace internal {

class Filter {
 public:
  struct Entry {
    double f;
    double h;
  };

  explicit Filter(double margin) : margin_(margin) {}

  // True if no entry (the temporary one included) dominates (f, h).
  // Non-finite values are never acceptable.
  bool IsAcceptable(double f, double h) const;

  // Adds (f − αh, (1 − α)h) as the temporary entry, replacing one that was
  // neither kept nor dropped.
  void AddTemporary(double f, double h);
  // Makes the temporary entry permanent; entries it dominates are removed,
  // since they can no longer decide anything.
  void KeepTemporary();
  void DropTemporary();

  // Permanent entries plus the temporary one, if any.
  int size() const;
  const std::vector<Entry>& permanent_entries() const { return entries_; }
  bool has_temporary() const { return has_temporary_; }

 private:
  double margin_;
  std::vector<Entry> entries_;
  Entry temporary_{0.0, 0.0};
  bool has_temporary_ = false;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_FILTER_H_
