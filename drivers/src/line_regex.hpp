#pragma once
// The regular expression of a line format (block.format `regex:`), behind a
// small interface so that std::regex is compiled in one place. Internal.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace standcal::drivers::detail {

class LineRegex {
 public:
  // ECMAScript syntax. On failure ok() is false and error() says why.
  explicit LineRegex(const std::string& pattern);
  ~LineRegex();
  bool ok() const { return impl_ != nullptr; }
  const std::string& error() const { return error_; }
  int groups() const;
  // Whether the whole of `text` matches; groups[n - 1] = capture group n
  // (empty when it did not take part).
  bool Match(std::string_view text, std::vector<std::string_view>& groups) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
};

}  // namespace standcal::drivers::detail
