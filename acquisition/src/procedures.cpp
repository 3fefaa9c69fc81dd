#include "acquisition/procedures.h"

#include <utility>

namespace sb::acq {

std::string_view toString(Approach approach) {
  return nameOf(kApproachNames, approach);
}

std::string_view Procedure::analysis() const {
  if (!analyse) return analysis_tag::kNone;
  return std::visit([](const auto& s) { return std::decay_t<decltype(s)>::kAnalysis; }, spec);
}

namespace {

// Every alternative of ProcedureSpec, default-constructed: the list walked by name.
template <std::size_t... I>
std::vector<ProcedureSpec> allKinds(std::index_sequence<I...>) {
  return {ProcedureSpec(std::in_place_index<I>)...};
}

std::vector<ProcedureSpec> allKinds() {
  return allKinds(std::make_index_sequence<std::variant_size_v<ProcedureSpec>>{});
}

std::string_view kindOf(const ProcedureSpec& spec) {
  return std::visit([](const auto& s) { return std::decay_t<decltype(s)>::kKind; }, spec);
}

}  // namespace

std::string_view Procedure::kind() const {
  return kindOf(spec);
}

std::vector<std::string_view> procedureKinds() {
  std::vector<std::string_view> out;
  for (const auto& spec : allKinds()) out.push_back(kindOf(spec));
  return out;
}

std::optional<ProcedureSpec> procedureOfKind(std::string_view kind) {
  for (auto& spec : allKinds()) {
    if (kindOf(spec) == kind) return std::move(spec);
  }
  return std::nullopt;
}

}  // namespace sb::acq
