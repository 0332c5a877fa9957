// GCC 12 reports -Wmaybe-uninitialized inside libstdc++'s <regex> (a
// std::function in its NFA states) when optimising with sanitizers: a false
// positive in the library's code, silenced for this file only.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "line_regex.hpp"

#include <regex>

namespace standcal::drivers::detail {

struct LineRegex::Impl {
  std::regex re;
};

LineRegex::LineRegex(const std::string& pattern) {
  try {
    auto impl = std::make_unique<Impl>();
    impl->re = std::regex(pattern, std::regex::ECMAScript);
    impl_ = std::move(impl);
  } catch (const std::regex_error& e) {
    error_ = e.what();
  }
}

LineRegex::~LineRegex() = default;

int LineRegex::groups() const { return impl_ ? static_cast<int>(impl_->re.mark_count()) : 0; }

bool LineRegex::Match(std::string_view text, std::vector<std::string_view>& groups) const {
  groups.clear();
  if (!impl_) return false;
  std::match_results<std::string_view::const_iterator> m;
  if (!std::regex_match(text.begin(), text.end(), m, impl_->re)) return false;
  for (size_t c = 1; c < m.size(); ++c)
    groups.push_back(
        m[c].matched ? text.substr(static_cast<size_t>(m[c].first - text.begin()), static_cast<size_t>(m[c].length()))
                     : std::string_view());
  return true;
}

}  // namespace standcal::drivers::detail
