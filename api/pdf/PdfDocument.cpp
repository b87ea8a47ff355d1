#include "api/pdf/PdfDocument.h"

#include "api/Text.h"

#include <cairo-pdf.h>
#include <cairo.h>
#include <librsvg/rsvg.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#if defined(__SANITIZE_ADDRESS__)
// fontconfig, under cairo's and librsvg's text, keeps the font patterns it loads for the
// process's life, and LeakSanitizer reports them at exit: the library's cache, not a leak of
// ours. Every binary that draws a PDF links this object, so each gets the suppression.
extern "C" const char* __lsan_default_suppressions();
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libfontconfig.so\n";
}
#endif

namespace towerscan::api {
namespace {

// A4 in points; the content frame leaves room for the footer.
constexpr double kPageWidth = 595.276;
constexpr double kPageHeight = 841.89;
constexpr double kMargin = 48.0;
constexpr double kContentWidth = kPageWidth - 2.0 * kMargin;
constexpr double kBottom = kPageHeight - kMargin - 16.0;
constexpr double kFooterBaseline = kPageHeight - 30.0;
constexpr double kLabelWidth = 132.0;
constexpr double kCellPad = 3.0;

struct Rgb {
  double r, g, b;
};

Rgb hex(unsigned value) {
  return {static_cast<double>((value >> 16) & 0xFF) / 255.0,
          static_cast<double>((value >> 8) & 0xFF) / 255.0,
          static_cast<double>(value & 0xFF) / 255.0};
}

// The pictures' colours (docs/REPORT.md, "Pictures").
Rgb toneColour(Tone tone) {
  switch (tone) {
    case Tone::Muted:
      return hex(0x5f6368);
    case Tone::Pass:
      return hex(0x2e7d32);
    case Tone::Fail:
      return hex(0xc62828);
    case Tone::Accent:
      return hex(0x1f4e9c);
    case Tone::Ink:
      break;
  }
  return hex(0x222222);
}

void setColour(cairo_t* cr, Rgb c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
}

struct SurfaceFree {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextFree {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceFree>;
using Context = std::unique_ptr<cairo_t, ContextFree>;

// cairo refuses invalid UTF-8 (and stays in error); such bytes, e.g. of a CLI path, become '?'.
std::string clean(std::string_view text) {
  std::string out(text);
  if (isValidUtf8(text)) return out;
  for (char& c : out) {
    if (static_cast<unsigned char>(c) >= 0x80) c = '?';
  }
  return out;
}

void setFont(cairo_t* cr, const TextStyle& style) {
  cairo_select_font_face(cr, style.mono ? "monospace" : "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         style.bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, style.size_pt);
  setColour(cr, toneColour(style.tone));
}

double advance(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

void show(cairo_t* cr, double x, double baseline, const std::string& text) {
  cairo_move_to(cr, x, baseline);
  cairo_show_text(cr, text.c_str());
}

double lineHeight(const TextStyle& style) {
  return style.size_pt * 1.32;
}

std::size_t nextChar(const std::string& text, std::size_t i) {
  ++i;
  while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) ++i;
  return i;
}

// `text` in lines at most `width` wide (in the current font): broken at spaces, and a word
// wider than the line between characters.
std::vector<std::string> wrap(cairo_t* cr, std::string_view raw, double width) {
  const std::string text = clean(raw);
  std::vector<std::string> lines;
  std::string line;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    std::string word = text.substr(start, end - start);
    start = end + 1;
    const std::string joined = line.empty() ? word : line + " " + word;
    if (advance(cr, joined) <= width) {
      line = joined;
      continue;
    }
    if (!line.empty()) lines.push_back(line);
    while (word.size() > 1 && advance(cr, word) > width) {
      std::size_t cut = nextChar(word, 0);
      for (std::size_t next = nextChar(word, cut);
           next <= word.size() && advance(cr, word.substr(0, next)) <= width;
           next = nextChar(word, next))
        cut = next;
      lines.push_back(word.substr(0, cut));
      word.erase(0, cut);
    }
    line = word;
  }
  lines.push_back(line);
  return lines;
}

cairo_status_t appendBytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// cairo's PDF date wants ISO 8601 to the second: "2026-12-12T10:00:00.123Z" loses its fraction.
std::string pdfDate(const std::string& iso) {
  if (iso.size() < 19) return iso;
  return iso.substr(0, 19) + "Z";
}

}  // namespace

struct PdfDocument::Impl {
  PdfInfo info;
  std::vector<Surface> pages;
  Context cr;
  double y = 0.0;
  bool blank = true;

  // A drawing error stays in its context; it must not vanish with the page's context.
  void checkDrawing() const {
    if (cr && cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error(std::string("pdf: cairo: ") +
                               cairo_status_to_string(cairo_status(cr.get())));
  }
  void newPage() {
    checkDrawing();
    const cairo_rectangle_t extents{0.0, 0.0, kPageWidth, kPageHeight};
    pages.emplace_back(cairo_recording_surface_create(CAIRO_CONTENT_COLOR_ALPHA, &extents));
    cr.reset(cairo_create(pages.back().get()));
    y = kMargin;
    blank = true;
  }
  // Room for `height` more, else the next page (a block taller than a page starts one).
  void ensure(double height) {
    if (y + height > kBottom && !blank) newPage();
    blank = false;
  }
  void rule(double at, double grey, double x0 = kMargin, double x1 = kMargin + kContentWidth) {
    cairo_set_source_rgb(cr.get(), grey, grey, grey);
    cairo_set_line_width(cr.get(), 0.5);
    cairo_move_to(cr.get(), x0, at);
    cairo_line_to(cr.get(), x1, at);
    cairo_stroke(cr.get());
  }
  // Wrapped lines, each kept on a page.
  void lines(std::string_view text, const TextStyle& style, double x, double width) {
    setFont(cr.get(), style);
    for (const std::string& line : wrap(cr.get(), text, width)) {
      ensure(lineHeight(style));
      setFont(cr.get(), style);
      y += lineHeight(style);
      show(cr.get(), x, y - 0.3 * style.size_pt, line);
    }
  }
  void tableHeader(const std::vector<TableColumn>& columns, const std::vector<double>& x,
                   const std::vector<double>& w) {
    const TextStyle style{7.5, true, false, Tone::Muted};
    setFont(cr.get(), style);
    std::vector<std::vector<std::string>> titles;
    std::size_t most = 1;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      titles.push_back(wrap(cr.get(), columns[c].title, w[c] - 2.0 * kCellPad));
      most = std::max(most, titles.back().size());
    }
    const double height = lineHeight(style) * static_cast<double>(most) + 2.0 * kCellPad;
    cairo_set_source_rgb(cr.get(), 0.93, 0.94, 0.95);
    cairo_rectangle(cr.get(), kMargin, y, kContentWidth, height);
    cairo_fill(cr.get());
    setFont(cr.get(), style);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      double baseline = y + kCellPad + style.size_pt;
      for (const std::string& line : titles[c]) {
        const double at = columns[c].right_aligned
                              ? x[c] + w[c] - kCellPad - advance(cr.get(), line)
                              : x[c] + kCellPad;
        show(cr.get(), at, baseline, line);
        baseline += lineHeight(style);
      }
    }
    y += height;
  }
};

PdfDocument::PdfDocument(PdfInfo info) : impl_(std::make_unique<Impl>()) {
  impl_->info = std::move(info);
  impl_->newPage();
}

PdfDocument::~PdfDocument() = default;

void PdfDocument::title(std::string_view text, std::string_view subtitle) {
  Impl& d = *impl_;
  d.lines(text, {17.0, true, false, Tone::Accent}, kMargin, kContentWidth);
  d.y += 2.0;
  d.lines(subtitle, {9.0, false, false, Tone::Muted}, kMargin, kContentWidth);
  d.y += 5.0;
  d.rule(d.y, 0.6);
  d.y += 8.0;
}

void PdfDocument::banner(std::string_view text, std::string_view detail, bool pass) {
  Impl& d = *impl_;
  const TextStyle big{15.0, true, false, pass ? Tone::Pass : Tone::Fail};
  const TextStyle small{9.0, false, false, Tone::Ink};
  setFont(d.cr.get(), small);
  const std::vector<std::string> detail_lines = wrap(d.cr.get(), detail, kContentWidth - 20.0);
  const double height =
      16.0 + lineHeight(big) + lineHeight(small) * static_cast<double>(detail_lines.size());
  d.ensure(height + 8.0);
  cairo_t* cr = d.cr.get();  // ensure() may have started a page
  const Rgb edge = toneColour(big.tone);
  const Rgb tint = pass ? hex(0xe8f5e9) : hex(0xfdecea);
  cairo_rectangle(cr, kMargin, d.y, kContentWidth, height);
  setColour(cr, tint);
  cairo_fill_preserve(cr);
  setColour(cr, edge);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
  double at = d.y + 8.0 + big.size_pt;
  setFont(cr, big);
  show(cr, kMargin + 10.0, at, clean(text));
  at += lineHeight(big) - big.size_pt + small.size_pt;
  setFont(cr, small);
  for (const std::string& line : detail_lines) {
    show(cr, kMargin + 10.0, at, line);
    at += lineHeight(small);
  }
  d.y += height + 8.0;
}

void PdfDocument::heading(std::string_view text, double keep_pt) {
  Impl& d = *impl_;
  const TextStyle style{11.5, true, false, Tone::Accent};
  d.ensure(keep_pt);
  if (d.y > kMargin) d.y += 8.0;
  d.lines(text, style, kMargin, kContentWidth);
  d.y += 2.0;
  d.rule(d.y, 0.75);
  d.y += 4.0;
}

void PdfDocument::paragraph(std::string_view text, const TextStyle& style) {
  impl_->lines(text, style, kMargin, kContentWidth);
  impl_->y += 2.0;
}

void PdfDocument::fields(const std::vector<std::pair<std::string, std::string>>& rows) {
  Impl& d = *impl_;
  const TextStyle label{8.0, true, false, Tone::Muted};
  const TextStyle value{9.0, false, false, Tone::Ink};
  const double value_x = kMargin + kLabelWidth;
  const double value_width = kContentWidth - kLabelWidth;
  for (const auto& [name, text] : rows) {
    setFont(d.cr.get(), value);
    const std::vector<std::string> lines = wrap(d.cr.get(), text, value_width);
    const double height = lineHeight(value) * static_cast<double>(lines.size()) + 3.0;
    d.ensure(height);
    cairo_t* cr = d.cr.get();
    setFont(cr, label);
    show(cr, kMargin, d.y + value.size_pt + 1.0, clean(name));
    setFont(cr, value);
    double at = d.y + value.size_pt + 1.0;
    for (const std::string& line : lines) {
      show(cr, value_x, at, line);
      at += lineHeight(value);
    }
    d.y += height;
    d.rule(d.y - 1.0, 0.88);
  }
}

void PdfDocument::table(const std::vector<TableColumn>& columns,
                        const std::vector<TableRow>& rows) {
  Impl& d = *impl_;
  const double total = std::accumulate(columns.begin(), columns.end(), 0.0,
                                       [](double s, const TableColumn& c) { return s + c.share; });
  std::vector<double> x;
  std::vector<double> w;
  double at = kMargin;
  for (const TableColumn& c : columns) {
    x.push_back(at);
    w.push_back(kContentWidth * c.share / total);
    at += w.back();
  }
  d.ensure(3.0 * lineHeight({}) + 4.0 * kCellPad);
  d.tableHeader(columns, x, w);
  for (const TableRow& row : rows) {
    std::vector<std::vector<std::string>> cells(columns.size());
    double height = 0.0;
    for (std::size_t c = 0; c < columns.size() && c < row.size(); ++c) {
      setFont(d.cr.get(), row[c].style);
      cells[c] = wrap(d.cr.get(), row[c].text, w[c] - 2.0 * kCellPad);
      height = std::max(height, lineHeight(row[c].style) * static_cast<double>(cells[c].size()));
    }
    height += 2.0 * kCellPad;
    if (d.y + height > kBottom) {
      d.newPage();
      d.tableHeader(columns, x, w);
    }
    d.blank = false;
    cairo_t* cr = d.cr.get();
    for (std::size_t c = 0; c < cells.size() && c < row.size(); ++c) {
      setFont(cr, row[c].style);
      double baseline = d.y + kCellPad + row[c].style.size_pt;
      for (const std::string& line : cells[c]) {
        const double left =
            columns[c].right_aligned ? x[c] + w[c] - kCellPad - advance(cr, line) : x[c] + kCellPad;
        show(cr, left, baseline, line);
        baseline += lineHeight(row[c].style);
      }
    }
    d.y += height;
    d.rule(d.y, 0.85);
  }
  d.y += 4.0;
}

void PdfDocument::columns(const std::vector<std::string>& lines, int count,
                          const TextStyle& style) {
  Impl& d = *impl_;
  const double gap = 14.0;
  const double width = (kContentWidth - gap * (count - 1)) / count;
  setFont(d.cr.get(), style);
  std::vector<std::string> wrapped;
  for (const std::string& line : lines) {
    const std::vector<std::string> parts = wrap(d.cr.get(), line, width - 8.0);
    for (std::size_t i = 0; i < parts.size(); ++i) wrapped.push_back((i ? "    " : "") + parts[i]);
  }
  const double lh = lineHeight(style);
  std::size_t next = 0;
  while (next < wrapped.size()) {
    d.ensure(4.0 * lh);
    const auto room = static_cast<std::size_t>(std::max(1.0, std::floor((kBottom - d.y) / lh)));
    const std::size_t left = wrapped.size() - next;
    const std::size_t per_column = std::min(
        room, (left + static_cast<std::size_t>(count) - 1) / static_cast<std::size_t>(count));
    setFont(d.cr.get(), style);
    for (int c = 0; c < count && next < wrapped.size(); ++c) {
      for (std::size_t r = 0; r < per_column && next < wrapped.size(); ++r, ++next) {
        show(d.cr.get(), kMargin + c * (width + gap), d.y + lh * static_cast<double>(r + 1),
             wrapped[next]);
      }
    }
    d.y += lh * static_cast<double>(per_column) + 2.0;
    if (next < wrapped.size()) d.newPage();
  }
}

void PdfDocument::picture(std::string_view svg, std::string_view caption, double max_height_pt) {
  Impl& d = *impl_;
  GError* error = nullptr;
  RsvgHandle* handle =
      rsvg_handle_new_from_data(reinterpret_cast<const guint8*>(svg.data()), svg.size(), &error);
  const auto failed = [&](const char* what) {
    std::string message = std::string("pdf: librsvg cannot ") + what + " the picture";
    if (error) {
      message += std::string(": ") + error->message;
      g_error_free(error);
    }
    if (handle) g_object_unref(handle);
    return std::runtime_error(message);
  };
  if (!handle) throw failed("read");
  gdouble width_px = 0.0;
  gdouble height_px = 0.0;
  if (!rsvg_handle_get_intrinsic_size_in_pixels(handle, &width_px, &height_px) ||
      !(width_px > 0.0) || !(height_px > 0.0))
    throw failed("size");
  const double scale = std::min(kContentWidth / width_px, max_height_pt / height_px);
  const TextStyle caption_style{8.0, false, false, Tone::Muted};
  d.ensure(height_px * scale + 2.0 * lineHeight(caption_style) + 6.0);
  cairo_t* cr = d.cr.get();
  cairo_save(cr);
  cairo_translate(cr, kMargin + (kContentWidth - width_px * scale) / 2.0, d.y);
  cairo_scale(cr, scale, scale);
  const RsvgRectangle viewport{0.0, 0.0, width_px, height_px};
  const bool drawn = rsvg_handle_render_document(handle, cr, &viewport, &error);
  cairo_restore(cr);
  if (!drawn) throw failed("draw");
  g_object_unref(handle);
  cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
  cairo_set_line_width(cr, 0.5);
  cairo_rectangle(cr, kMargin + (kContentWidth - width_px * scale) / 2.0, d.y, width_px * scale,
                  height_px * scale);
  cairo_stroke(cr);
  d.y += height_px * scale + 2.0;
  d.lines(caption, caption_style, kMargin, kContentWidth);
  d.y += 6.0;
}

void PdfDocument::signature(const std::vector<std::string>& labels, double box_pt) {
  Impl& d = *impl_;
  const TextStyle label{9.0, true, false, Tone::Ink};
  d.ensure(34.0 * static_cast<double>(labels.size()) + box_pt + 24.0);
  for (const std::string& name : labels) {
    d.y += 30.0;
    setFont(d.cr.get(), label);
    show(d.cr.get(), kMargin, d.y, clean(name));
    cairo_set_source_rgb(d.cr.get(), 0.2, 0.2, 0.2);
    cairo_set_line_width(d.cr.get(), 0.8);
    cairo_move_to(d.cr.get(), kMargin + kLabelWidth, d.y + 2.0);
    cairo_line_to(d.cr.get(), kMargin + kContentWidth, d.y + 2.0);
    cairo_stroke(d.cr.get());
  }
  if (box_pt <= 0.0) return;
  d.y += 22.0;
  setFont(d.cr.get(), label);
  show(d.cr.get(), kMargin, d.y, "Remarks");
  d.y += 4.0;
  cairo_set_source_rgb(d.cr.get(), 0.2, 0.2, 0.2);
  cairo_rectangle(d.cr.get(), kMargin, d.y, kContentWidth, box_pt);
  cairo_stroke(d.cr.get());
  d.y += box_pt + 6.0;
}

void PdfDocument::space(double pt) {
  impl_->y += pt;
}

void PdfDocument::pageBreak() {
  if (!impl_->blank) impl_->newPage();
}

std::string PdfDocument::finish() {
  Impl& d = *impl_;
  d.checkDrawing();
  d.cr.reset();
  std::string out;
  const Surface pdf(
      cairo_pdf_surface_create_for_stream(appendBytes, &out, kPageWidth, kPageHeight));
  cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_TITLE, clean(d.info.title).c_str());
  cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_SUBJECT,
                                 clean(d.info.subject).c_str());
  cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_AUTHOR,
                                 clean(d.info.author).c_str());
  cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_CREATOR,
                                 clean(d.info.author).c_str());
  if (!d.info.date.empty()) {
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_CREATE_DATE,
                                   pdfDate(d.info.date).c_str());
  }
  const Context cr(cairo_create(pdf.get()));
  const TextStyle footer{7.5, false, false, Tone::Muted};
  const std::size_t count = d.pages.size();
  for (std::size_t i = 0; i < count; ++i) {
    cairo_set_source_surface(cr.get(), d.pages[i].get(), 0.0, 0.0);
    cairo_paint(cr.get());
    cairo_set_source_rgb(cr.get(), 0.75, 0.75, 0.75);
    cairo_set_line_width(cr.get(), 0.5);
    cairo_move_to(cr.get(), kMargin, kFooterBaseline - 10.0);
    cairo_line_to(cr.get(), kMargin + kContentWidth, kFooterBaseline - 10.0);
    cairo_stroke(cr.get());
    setFont(cr.get(), footer);
    const std::string page = "page " + std::to_string(i + 1) + " of " + std::to_string(count);
    const double page_width = advance(cr.get(), page);
    std::vector<std::string> left =
        wrap(cr.get(), d.info.footer, kContentWidth - page_width - 20.0);
    show(cr.get(), kMargin, kFooterBaseline, left.front() + (left.size() > 1 ? " …" : ""));
    show(cr.get(), kMargin + kContentWidth - page_width, kFooterBaseline, page);
    cairo_show_page(cr.get());
  }
  const cairo_status_t drawing = cairo_status(cr.get());
  cairo_surface_finish(pdf.get());
  const cairo_status_t status =
      drawing != CAIRO_STATUS_SUCCESS ? drawing : cairo_surface_status(pdf.get());
  if (status != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string("pdf: cairo: ") + cairo_status_to_string(status));
  return out;
}

}  // namespace towerscan::api
