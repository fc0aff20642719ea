#pragma once
/// @file field_input.hpp  Tools' input (mvnav::av::FieldInput: a video, a motion-vector
/// log or a camera), their input flags, and OutputFile (mvnav::io::OutputFile).
#include "mvnav/av/field_input.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/io/output_file.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/mv_log.hpp"

#include <CLI/CLI.hpp>

#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::tools {

/// Motion fields from a video, a motion-vector log or a camera (the library's).
using FieldInput = mvnav::av::FieldInput;

/// Adds --threads, the slice threads of a video input's decoder (1..64, default shown).
void add_threads_flag(CLI::App& app, int& threads);

/// Adds --refine-iterations, the Lucas-Kanade steps that measure each block's motion on the
/// decoded pictures (0..10, default shown); `after_zero` ends the help's "(0 = the vectors
/// alone" with the tool's own words and the closing parenthesis.
void add_refine_flag(CLI::App& app, int& iterations, const std::string& after_zero);

/// A tool's text output: the library's (a file appears under its name only when complete).
using OutputFile = mvnav::io::OutputFile;

}  // namespace mvnav::tools
