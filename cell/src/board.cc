#include "pickplace/cell/board.h"

#include <fmt/format.h>
#include <cctype>
#include <charconv>
#include <cmath>

#include "pickplace/core/error.h"

namespace pickplace::cell {

bool Board::IsBlackAt(double x_mm, double y_mm) const {
  // Square c covers x in [(c - 1) s, c s]: c = floor(x / s) + 1.
  const double cf = std::floor(x_mm / square_mm) + 1.0;
  const double rf = std::floor(y_mm / square_mm) + 1.0;
  if (cf < 0.0 || rf < 0.0 || cf >= squares_cols || rf >= squares_rows) return false;
  return (static_cast<int>(cf) + static_cast<int>(rf)) % 2 == 0;
}

Eigen::Vector2d Board::MinCorner() const {
  return {-square_mm - margin_mm, -square_mm - margin_mm};
}

Eigen::Vector2d Board::MaxCorner() const {
  return {(squares_cols - 1) * square_mm + margin_mm, (squares_rows - 1) * square_mm + margin_mm};
}

void Board::Validate(std::string_view source) const {
  if (squares_rows < kMinSquares || squares_cols < kMinSquares) {
    throw Error(fmt::format("{}: board must have at least {}x{} squares, got {}x{}", source,
                            kMinSquares, kMinSquares, squares_rows, squares_cols));
  }
  if (squares_rows > kMaxSquares || squares_cols > kMaxSquares) {
    throw Error(fmt::format("{}: board {}x{} has more than {} squares on a side", source,
                            squares_rows, squares_cols, kMaxSquares));
  }
  if (!(square_mm > 0.0 && square_mm <= kMaxSquareMm)) {
    throw Error(fmt::format("{}: board square size must be in (0, {}] mm, got {}", source,
                            kMaxSquareMm, square_mm));
  }
  if (!(margin_mm >= 0.0 && margin_mm <= kMaxMarginMm)) {
    throw Error(fmt::format("{}: board margin must be in [0, {}] mm, got {}", source, kMaxMarginMm,
                            margin_mm));
  }
}

std::string Board::ToString() const {
  return fmt::format("{}x{}@{}mm+{}mm", squares_rows, squares_cols, square_mm, margin_mm);
}

namespace {

// A small scanner for "7x10@25mm+20mm": std::regex is avoided because it is slow to build and
// trips GCC 12's maybe-uninitialized warning under ASan.
class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool Consume(std::string_view token) {
    SkipSpace();
    if (text_.substr(pos_, token.size()) != token) return false;
    pos_ += token.size();
    return true;
  }
  bool Int(int* value) {
    SkipSpace();
    const auto [ptr, ec] =
        std::from_chars(text_.data() + pos_, text_.data() + text_.size(), *value);
    if (ec != std::errc()) return false;
    pos_ = static_cast<size_t>(ptr - text_.data());
    return true;
  }
  bool Double(double* value) {
    SkipSpace();
    const auto [ptr, ec] =
        std::from_chars(text_.data() + pos_, text_.data() + text_.size(), *value);
    if (ec != std::errc()) return false;
    pos_ = static_cast<size_t>(ptr - text_.data());
    return true;
  }
  bool AtEnd() {
    SkipSpace();
    return pos_ == text_.size();
  }

 private:
  std::string_view text_;
  size_t pos_ = 0;
};

}  // namespace

Board Board::Parse(std::string_view text) {
  Board board;
  Scanner scan(text);
  bool ok = scan.Int(&board.squares_rows) && scan.Consume("x") && scan.Int(&board.squares_cols) &&
            scan.Consume("@") && scan.Double(&board.square_mm);
  if (ok) scan.Consume("mm");
  if (ok && scan.Consume("+")) {
    ok = scan.Double(&board.margin_mm);
    if (ok) scan.Consume("mm");
  }
  if (!ok || !scan.AtEnd()) {
    throw Error(
        fmt::format("board '{}': expected ROWSxCOLS@SIZEmm in squares, e.g. 7x10@25mm (optionally "
                    "+20mm margin)",
                    text));
  }
  board.Validate(fmt::format("board '{}'", text));
  return board;
}

}  // namespace pickplace::cell
