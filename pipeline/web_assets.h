#pragma once
// The browser code report.html carries: plotly.js (npm, pipeline/web/package-lock.json; MIT)
// and the report's own script and style sheet (pipeline/web/), compiled into the binary so a
// report needs no network and no installed files.
#include <string_view>

namespace arthro::pipeline {

std::string_view plotly_js();
std::string_view plotly_licence();
std::string_view report_js();
std::string_view report_css();

}  // namespace arthro::pipeline
