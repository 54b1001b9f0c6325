#include "pipeline/web_assets.h"

// Each file is placed in .rodata by the assembler (.incbin); the paths and ARTHRO_WEB_HASH (the
// files' hash, so a compiler cache never serves a stale object) come from pipeline/CMakeLists.txt.
#define ARTHRO_INCBIN(name, file)                                              \
  __asm__(".section .rodata\n"                                                 \
          ".global " #name "_begin\n"                                          \
          ".balign 16\n" #name "_begin:\n"                                     \
          ".incbin \"" file "\"\n"                                             \
          ".global " #name "_end\n" #name "_end:\n"                            \
          ".byte 0\n"                                                          \
          ".previous\n");                                                      \
  extern "C" const char name##_begin[];                                        \
  extern "C" const char name##_end[];

ARTHRO_INCBIN(arthro_plotly_js, ARTHRO_PLOTLY_JS)
ARTHRO_INCBIN(arthro_plotly_licence, ARTHRO_PLOTLY_LICENCE)
ARTHRO_INCBIN(arthro_report_js, ARTHRO_REPORT_JS)
ARTHRO_INCBIN(arthro_report_css, ARTHRO_REPORT_CSS)

namespace arthro::pipeline {

namespace {
[[maybe_unused]] constexpr const char* kWebHash = ARTHRO_WEB_HASH;
std::string_view view(const char* begin, const char* end) { return {begin, static_cast<std::size_t>(end - begin)}; }
}  // namespace

std::string_view plotly_js() { return view(arthro_plotly_js_begin, arthro_plotly_js_end); }
std::string_view plotly_licence() { return view(arthro_plotly_licence_begin, arthro_plotly_licence_end); }
std::string_view report_js() { return view(arthro_report_js_begin, arthro_report_js_end); }
std::string_view report_css() { return view(arthro_report_css_begin, arthro_report_css_end); }

}  // namespace arthro::pipeline
