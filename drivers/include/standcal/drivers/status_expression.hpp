#pragma once
// Status flags as expressions over named bits of one or several status words
// (command-set descriptions, `status_flags:` and `bits:`, docs/protocols.md
// §5): "moving" = any(alpha_moving, beta_moving), "in position" =
// all(2, 3), "enabled" = not(drive_off). A word is a value a reply reads
// into {status} or {status.NAME}; per-axis exchanges read `alpha.NAME` and
// `beta.NAME`. Pure; parsed at load, evaluated on every status reply.
//
// Grammar: EXPR = any(EXPR, ...) | all(EXPR, ...) | not(EXPR) | ATOM, where
// ATOM is a bit's name from `bits:`, a bit number N of the word {status},
// or WORD.N / WORD.FLAG (FLAG: a flag of a tokens word, e.g. alpha.motion.moving).
#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace standcal::drivers {

// One bit of one status word; `axis` (0 alpha, 1 beta, -1 both / none) says
// which axis it reports (for the simulator, which writes the words).
struct StatusAtom {
  std::string word = "status";
  int bit = 0;
  int axis = -1;
  std::string Text() const;  // "alpha.axis.3"
};

struct StatusExpression {
  enum class Kind { kAtom, kAny, kAll, kNot };
  Kind kind = Kind::kAtom;
  StatusAtom atom;
  std::vector<StatusExpression> args;

  // The value over `words`; a word that is not there reads as 0 (the loader
  // refuses a flag whose words the status replies do not all read).
  bool Eval(const std::map<std::string, double>& words) const;
  void Words(std::set<std::string>& out) const;
  // The simulator's side: sets the atoms' bits in `words` so the expression
  // is `value`, each atom of an axis taking that axis's value (`per_axis`).
  // Exact for atoms, any, all and not over atoms: the expressions a
  // controller's manual gives ("moving" = bit 0 OR bit 1).
  void Assign(bool value, const std::array<bool, 2>& per_axis, std::map<std::string, double>& words) const;
  std::string Text() const;

  // `bits` are the named bits (`bits:`). A FLAG atom (WORD.moving) is the
  // bit a tokens converter sets for that flag (StatusFlagNames() order).
  // Returns nullopt with *error on a syntax error or an unknown name.
  static std::optional<StatusExpression> Parse(const std::string& text, const std::map<std::string, StatusAtom>& bits,
                                               std::string* error);
};

// The flags a status reply can show, in TurntableStatus order.
inline constexpr size_t kStatusFlags = 7;
using StatusFlagExpressions = std::array<std::optional<StatusExpression>, kStatusFlags>;

}  // namespace standcal::drivers
