#include "ceres_asker/internal/filter.h"

#include <algorithm>
#include <cmath>

namespace ceres_asker {
namespace internal {
namespace {

bool Dominates(const Filter::Entry& e, double f, double h) {
  return f >= e.f && h >= e.h;
}

}  // namespace

bool Filter::IsAcceptable(double f, double h) const {
  if (!std::isfinite(f) || !std::isfinite(h)) return false;
  if (has_temporary_ && Dominates(temporary_, f, h)) return false;
  for (const Entry& e : entries_) {
    if (Dominates(e, f, h)) return false;
  }
  return true;
}

void Filter::AddTemporary(double f, double h) {
  temporary_ = Entry{f - margin_ * h, (1.0 - margin_) * h};
  has_temporary_ = true;
}

void Filter::KeepTemporary() {
  if (!has_temporary_) return;
  const Entry t = temporary_;
  entries_.erase(std::remove_if(entries_.begin(), entries_.end(),
                                [&t](const Entry& e) {
                                  return Dominates(t, e.f, e.h);
                                }),
                 entries_.end());
  entries_.push_back(t);
  has_temporary_ = false;
}

void Filter::DropTemporary() { has_temporary_ = false; }

int Filter::size() const {
  return static_cast<int>(entries_.size()) + (has_temporary_ ? 1 : 0);
}

}  // namespace internal
}  // namespace ceres_asker
