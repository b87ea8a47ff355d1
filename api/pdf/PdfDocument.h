#pragma once
/// A small flowing layout on A4 pages, written as PDF by cairo, with SVG pictures drawn by
/// librsvg: the signed reports (api/pdf/ReportPdf.h) are built from its blocks. cairo and
/// librsvg appear only in PdfDocument.cpp. Text goes in as UTF-8 (invalid bytes become '?'),
/// stays text in the PDF (pdftotext reads it), and wraps at spaces, or anywhere in a word
/// wider than its column. Not thread-safe; one document per report.

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace towerscan::api {

enum class Tone { Ink, Muted, Pass, Fail, Accent };

struct TextStyle {
  double size_pt = 9.0;
  bool bold = false;
  bool mono = false;
  Tone tone = Tone::Ink;
};

struct TableColumn {
  std::string title;
  /// Share of the content width.
  double share = 0.1;
  bool right_aligned = false;
};

struct TableCell {
  std::string text;
  TextStyle style;
};
using TableRow = std::vector<TableCell>;

/// The document's PDF metadata and the line at the foot of every page.
struct PdfInfo {
  std::string title;
  std::string subject;
  std::string author;
  /// ISO 8601 (UTC); the PDF's creation date. Empty leaves cairo's own.
  std::string date;
  /// Left of the footer; the right says "page i of n".
  std::string footer;
};

class PdfDocument {
 public:
  explicit PdfDocument(PdfInfo info);
  ~PdfDocument();
  PdfDocument(const PdfDocument&) = delete;
  PdfDocument& operator=(const PdfDocument&) = delete;

  /// The document's title and the line under it.
  void title(std::string_view text, std::string_view subtitle);
  /// A framed verdict: `text` large in green (pass) or red, `detail` under it.
  void banner(std::string_view text, std::string_view detail, bool pass);
  /// A section heading; starts a new page when fewer than `keep_pt` would follow it here.
  void heading(std::string_view text, double keep_pt = 90.0);
  void paragraph(std::string_view text, const TextStyle& style = {});
  /// Label and value rows (the title block): labels in a narrow column, values wrapped.
  void fields(const std::vector<std::pair<std::string, std::string>>& rows);
  /// A ruled table; its header is repeated on each page it continues on.
  void table(const std::vector<TableColumn>& columns, const std::vector<TableRow>& rows);
  /// Lines set in `count` columns, filled top to bottom (the parameters' annex).
  void columns(const std::vector<std::string>& lines, int count, const TextStyle& style);
  /// An SVG picture scaled to the content width and at most `max_height_pt` tall (kept on
  /// one page), with `caption` under it. Throws std::runtime_error when librsvg cannot read it.
  void picture(std::string_view svg, std::string_view caption, double max_height_pt);
  /// Labelled lines to write on, and a framed box for remarks `box_pt` tall.
  void signature(const std::vector<std::string>& labels, double box_pt);
  void space(double pt);
  void pageBreak();
  /// The finished PDF. Throws std::runtime_error when cairo reports an error.
  [[nodiscard]] std::string finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace towerscan::api
