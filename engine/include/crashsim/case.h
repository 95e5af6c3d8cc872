// Case files in, Model out. The only door from JSON into the engine.
#pragma once
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "crashsim/errors.h"
#include "crashsim/model.h"

namespace crashsim {

struct CaseOptions {
  std::string assets_dir;  // holds vehicles/, surfaces.json, guardrails.json, ...
};

// A number set at an RFC 6901 JSON pointer of the case file before it is read (reconstruction unknowns,
// uncertain inputs). The pointer's parent must exist; the member may be new (the reader then checks it as
// any key: unknown keys are refused with the pointer). One exception, for friction unknowns: a pointer
// /surfaces/NAME/KEY creates the case's own "surfaces" map and its NAME entry when missing, so that a
// library surface can be overridden one key at a time (docs/case-format.md).
struct CaseValue {
  std::string pointer;
  double value = 0;
};

class CaseSource;  // a case file read (regular file, size-limited) and JSON-parsed once; opaque

// Reads and JSON-parses a case file; checks nothing else yet. Throws InputError.
std::shared_ptr<const CaseSource> read_case(const std::string& path, const CaseOptions& options);

// How the runs of a sweep model the brake lines (docs/uncertainty.md, "brake_lines"): as the case says, or every
// vehicle's lines forced to one scheme, exactly as if each vehicle's "brakes" section said `"lines": ...`.
enum class BrakeLines { as_case, lumped, distributed };

// Reads, checks and converts a case with `values` set; builds the road (shared between calls whose values
// touch neither /road nor /surfaces). Thread-safe: many threads may compile from one source at once.
// Throws InputError naming the file and pointer.
Model load_case(const CaseSource& source, const std::vector<CaseValue>& values = {},
                BrakeLines lines = BrakeLines::as_case);
// The same without settling the vehicles on the road: simulate() settles them (vehicle_init) and throws
// std::runtime_error where that fails, instead of this throwing InputError. For a study's samples, each run at
// once: load_case's check would settle every vehicle a second time (a quarter of a 5 s sample's CPU time).
Model load_case_unsettled(const CaseSource& source, const std::vector<CaseValue>& values, BrakeLines lines);

// read_case + load_case without values.
Model load_case(const std::string& path, const CaseOptions& options);
// The same from the file's bytes already in memory; `path` names it in errors and locates relative files.
Model load_case_text(const std::string& text, const std::string& path, const CaseOptions& options);

// One value the case sets, for the expert's report: only values that differ from the preset's are listed.
struct CaseInput {
  std::string pointer;  // JSON pointer into the case: "/vehicle/mass_kg"
  std::string value;    // as written: strings bare, numbers and arrays as compact JSON
  std::string unit;     // from the key's suffix ("kg" for _kg); empty for dimensionless values and text
  std::string preset;   // the preset's value this one replaces; empty when no preset gives one
};

// A preset or surface the case uses, with the literature its asset file cites.
struct PresetSource {
  std::string kind;  // "vehicle", "brakes" or "surface"
  std::string name;
  std::string file;         // relative to the assets directory ("vehicles/compact_car.json"); empty: the case's own
  std::string description;  // the asset's description; for a surface its friction values
  std::vector<std::pair<std::string, std::string>> sources;  // key and citation, as in the asset's "sources"
};

struct CaseInputs {
  std::string name, description;
  std::vector<CaseInput> values;  // in the case file's order
  std::vector<PresetSource> presets;
};

// Checks the case as load_case does (InputError), then lists its inputs.
CaseInputs case_inputs(const std::string& path, const CaseOptions& options);
// The unit a key's suffix names, in ASCII: "km/h" for "speed_kmh", "N/m" for "spring_N_per_m", "m^2" for
// "drag_area_m2"; "" for none. The editor's fields and the report's tables use it.
std::string unit_of_key(const std::string& key);

// The case file's text with `values` set (2-space indented JSON): a case runnable as is.
std::string case_text(const CaseSource& source, const std::vector<CaseValue>& values);

// The path and SHA-256 (hex) of the bytes a source was read from.
const std::string& case_path(const CaseSource& source);
const std::string& case_sha256(const CaseSource& source);

// "PATH: line L, column C: malformed JSON: detail" for a parser error at 1-based byte `byte` of `text`.
std::string json_syntax_error(const std::string& path, const std::string& text, std::size_t byte,
                              const std::string& detail);

// Input files are read whole, but only regular files (a FIFO or /dev/zero would hang or never end) of at most
// max_bytes; anything else is an InputError naming the path.
constexpr std::size_t kMaxInputBytes = std::size_t{64} << 20;
std::string read_file_bytes(const std::string& path, std::size_t max_bytes = kMaxInputBytes);
// The case file's SHA-256 (hex), as recorded in every output.
std::string sha256_hex(const std::string& bytes);

}  // namespace crashsim
