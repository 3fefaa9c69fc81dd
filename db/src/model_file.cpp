#include "db/model_file.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <system_error>
#include <tuple>
#include <utility>

#include "db/safe_file.h"

namespace sb::db {
namespace {

// ordered_json: the file's keys come out in the order they are written below (the documented one).
using Json = nlohmann::ordered_json;

// A model file is a few kilobytes; anything far beyond is not one and is not read into memory.
constexpr std::uintmax_t kMaxFileBytes = 1 << 20;
// Amplitude and phase are derived from the coefficients; given in a file, they must agree with
// them to this much (per coefficient), which catches a contradiction, not a rounding.
constexpr double kDerivedTolerancePx = 1e-6;
constexpr double kMaxSmallAngleDeg = 5.0;  // BenchGeometry's bound on mounting and collimator angles

constexpr std::string_view kPixelCentre = "pixel_centre";

std::string_view kindName(ModelKind kind) {
  return kind == ModelKind::Sine ? "sine" : "harmonics";
}

std::string_view phaseReferenceName(PhaseReference reference) {
  return reference == PhaseReference::EstimatedPosition ? "estimated_position" : "true_position";
}

analysis::CalibParam calibParamAt(std::size_t i) {
  return static_cast<analysis::CalibParam>(i);
}

bool sameComponents(const std::optional<analysis::AngleComponents>& a,
                    const std::optional<analysis::AngleComponents>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || (a->xArcsec == b->xArcsec && a->yArcsec == b->yArcsec && a->totalArcsec == b->totalArcsec);
}

// ---- writing ----

Json rangeJson(const AngleRangeDeg& range) {
  return Json::array({range.minDeg, range.maxDeg});
}

Json componentsJson(const analysis::AngleComponents& c) {
  Json j;
  j["x"] = c.xArcsec;
  j["y"] = c.yArcsec;
  j["total"] = c.totalArcsec;
  return j;
}

Json axisJson(const AxisCompensationModel& axis) {
  Json j;
  j["kind"] = kindName(axis.kind);
  if (!axis.sourceSequence.empty()) j["source_sequence"] = axis.sourceSequence;
  j["offset_px"] = axis.model.offsetPx;
  if (axis.offsetSePx) j["offset_se_px"] = *axis.offsetSePx;
  // Coefficient arrays of different lengths are written as they are (a key missing where one is
  // short), so that the check writeModelFile makes on the text refuses them.
  const std::size_t count = std::max(axis.model.cosPx.size(), axis.model.sinPx.size());
  Json harmonics = Json::array();
  for (std::size_t i = 0; i < count; ++i) {
    Json h;
    h["k"] = i + 1;
    const bool both = i < axis.model.cosPx.size() && i < axis.model.sinPx.size();
    if (i < axis.model.cosPx.size()) h["cos_px"] = axis.model.cosPx[i];
    if (i < axis.model.sinPx.size()) h["sin_px"] = axis.model.sinPx[i];
    if (both) {
      const double a = axis.model.cosPx[i];
      const double b = axis.model.sinPx[i];
      h["amplitude_px"] = std::hypot(a, b);
      h["phase_rad"] = std::atan2(a, b);  // A_k sin(2 pi k x + phi_k), as analysis::HarmonicTerm
    }
    if (i < axis.harmonicSe.size()) {
      h["amplitude_se_px"] = axis.harmonicSe[i].amplitudePx;
      h["phase_se_rad"] = axis.harmonicSe[i].phaseRad;
    }
    harmonics.push_back(std::move(h));
  }
  j["harmonics"] = std::move(harmonics);
  return j;
}

Json fieldJson(const FieldRegion& field) {
  Json j = Json::object();
  if (field.outerDeg) j["outer_deg"] = rangeJson(*field.outerDeg);
  if (field.innerDeg) j["inner_deg"] = rangeJson(*field.innerDeg);
  if (field.maxFieldAngleDeg) j["max_field_angle_deg"] = *field.maxFieldAngleDeg;
  return j;
}

Json calibrationJson(const ModelCalibration& calibration) {
  Json j;
  if (!calibration.sourceSequence.empty()) j["source_sequence"] = calibration.sourceSequence;
  Json parameters;
  for (std::size_t i = 0; i < analysis::kCalibParamCount; ++i) {
    const auto& p = calibration.parameters[i];
    Json entry;
    entry["value"] = p.value;
    if (p.standardError) entry["se"] = *p.standardError;
    parameters[std::string(analysis::calibParamName(calibParamAt(i)))] = std::move(entry);
  }
  j["parameters"] = std::move(parameters);
  if (calibration.rmsResidualPx) j["rms_residual_px"] = *calibration.rmsResidualPx;
  if (calibration.accuracyBeforeArcsec || calibration.accuracyAfterArcsec) {
    Json accuracy = Json::object();
    if (calibration.accuracyBeforeArcsec)
      accuracy["before"] = componentsJson(*calibration.accuracyBeforeArcsec);
    if (calibration.accuracyAfterArcsec) accuracy["after"] = componentsJson(*calibration.accuracyAfterArcsec);
    j["accuracy_arcsec"] = std::move(accuracy);
  }
  return j;
}

// ---- reading ----

std::string escapePointerToken(std::string_view token) {
  std::string out;
  for (const char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

// Keeps the first content error only: one clear message, and the parse reads on with defaults
// (whose values no longer matter) instead of checking every step.
class Problems {
 public:
  explicit Problems(std::string_view origin) : origin_(origin) {}
  void report(const std::string& pointer, const std::string& message) {
    if (first_) return;
    const std::string where = pointer.empty() ? std::string(origin_) : std::string(origin_) + ": " + pointer;
    first_ = Error{Errc::Config, where + ": " + message, 0};
  }
  bool any() const { return first_.has_value(); }
  const Error& first() const { return *first_; }

 private:
  std::string_view origin_;
  std::optional<Error> first_;
};

// One JSON object of the file: its keys read by name, each one marked, so that finish() can
// refuse the keys no one asked for (a misspelt optional key must not be silently dropped).
class ObjectReader {
 public:
  ObjectReader(Problems& problems, const Json* json, std::string pointer)
      : problems_(problems), json_(json), pointer_(std::move(pointer)) {
    if (json_ != nullptr && !json_->is_object()) {
      problems_.report(pointer_, "must be a JSON object");
      json_ = nullptr;
    }
  }

  std::string pointerOf(std::string_view key) const { return pointer_ + "/" + escapePointerToken(key); }
  const std::string& pointer() const { return pointer_; }
  bool present(std::string_view key) const { return json_ != nullptr && json_->contains(key); }

  // nullptr when absent (reported as missing when required) or when the object itself is unusable.
  const Json* get(std::string_view key, bool required) {
    if (json_ == nullptr) return nullptr;
    const auto it = json_->find(key);
    if (it == json_->end()) {
      if (required) problems_.report(pointerOf(key), "missing (a required key)");
      return nullptr;
    }
    seen_.emplace(key);
    return &*it;
  }

  std::optional<double> number(std::string_view key, bool required) {
    const Json* v = get(key, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_number() || !std::isfinite(v->get<double>())) {
      problems_.report(pointerOf(key), "must be a finite number");
      return std::nullopt;
    }
    return v->get<double>();
  }
  double number(std::string_view key) { return number(key, true).value_or(0.0); }

  std::optional<double> nonNegative(std::string_view key, bool required) {
    const auto v = number(key, required);
    if (v && *v < 0.0) problems_.report(pointerOf(key), fmt::format("must be >= 0, not {}", *v));
    return v;
  }

  std::optional<std::int64_t> integer(std::string_view key, bool required) {
    const Json* v = get(key, required);
    if (v == nullptr) return std::nullopt;
    if (!v->is_number_integer() ||
        (v->is_number_unsigned() && v->get<std::uint64_t>() > std::numeric_limits<std::int64_t>::max())) {
      problems_.report(pointerOf(key), "must be an integer");
      return std::nullopt;
    }
    return v->get<std::int64_t>();
  }

  // Required and non-empty when `required`; optional ones come back empty when absent, and may
  // not be given empty (absent says "not stated").
  std::string text(std::string_view key, bool required) {
    const Json* v = get(key, required);
    if (v == nullptr) return {};
    if (!v->is_string() || v->get_ref<const std::string&>().empty()) {
      problems_.report(pointerOf(key), "must be a non-empty string");
      return {};
    }
    return v->get<std::string>();
  }

  ObjectReader object(std::string_view key, bool required) {
    return ObjectReader(problems_, get(key, required), pointerOf(key));
  }

  // [min, max] in degrees.
  std::optional<AngleRangeDeg> range(std::string_view key, bool required) {
    const Json* v = get(key, required);
    if (v == nullptr) return std::nullopt;
    const auto pair = finitePair(*v, pointerOf(key));
    if (!pair) return std::nullopt;
    if (pair->first > pair->second) {
      problems_.report(pointerOf(key),
                       fmt::format("[min, max] with min {} above max {}", pair->first, pair->second));
      return std::nullopt;
    }
    if (std::abs(pair->first) > 180.0 || std::abs(pair->second) > 180.0) {
      problems_.report(pointerOf(key), "angles must lie within [-180, 180] deg");
      return std::nullopt;
    }
    return AngleRangeDeg{pair->first, pair->second};
  }

  std::optional<std::pair<double, double>> finitePair(const Json& v, const std::string& pointer) {
    if (!v.is_array() || v.size() != 2) {
      problems_.report(pointer, "must be an array of two numbers");
      return std::nullopt;
    }
    for (std::size_t i = 0; i < 2; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) {
        problems_.report(pointer + "/" + std::to_string(i), "must be a finite number");
        return std::nullopt;
      }
    }
    return std::pair{v[0].get<double>(), v[1].get<double>()};
  }

  void finish() {
    if (json_ == nullptr) return;
    for (const auto& item : json_->items()) {
      if (!seen_.contains(item.key())) {
        problems_.report(pointerOf(item.key()),
                         fmt::format("unknown key (not part of format version {})", kModelFileVersion));
        return;
      }
    }
  }

  Problems& problems() { return problems_; }

 private:
  Problems& problems_;
  const Json* json_;
  std::string pointer_;
  std::set<std::string, std::less<>> seen_;
};

// One of the names of an enumeration.
template <class T>
std::optional<T> choice(ObjectReader& object, std::string_view key,
                        std::initializer_list<std::pair<std::string_view, T>> names) {
  const std::string given = object.text(key, true);
  if (object.problems().any()) return std::nullopt;
  std::string expected;
  for (const auto& [name, value] : names) {
    if (given == name) return value;
    if (!expected.empty()) expected += ", ";
    expected += name;
  }
  object.problems().report(object.pointerOf(key), fmt::format("'{}' is not one of {}", given, expected));
  return std::nullopt;
}

// Gives the position of the first duplicated key: nlohmann keeps the last of two equal keys
// without a word, and a model whose coefficient is given twice is ambiguous.
class DuplicateKeyFinder {
 public:
  bool operator()(int /*depth*/, Json::parse_event_t event, const Json& parsed) {
    using Event = Json::parse_event_t;
    switch (event) {
      case Event::object_start:
        beginValue();
        levels_.push_back(Level{true, {}, {}, -1});
        break;
      case Event::array_start:
        beginValue();
        levels_.push_back(Level{false, {}, {}, -1});
        break;
      case Event::object_end:
      case Event::array_end:
        levels_.pop_back();
        break;
      case Event::key: {
        Level& top = levels_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second && !duplicate_) duplicate_ = pointer();
        break;
      }
      case Event::value:
        beginValue();
        break;
    }
    return true;
  }
  const std::optional<std::string>& duplicate() const { return duplicate_; }
  // Where the parse stopped inside a value (a number too large for a double throws there): the
  // value's own key or index, which the events have not counted yet.
  std::string pointerOfValueBeingRead() const {
    std::string out;
    for (std::size_t i = 0; i < levels_.size(); ++i) {
      const Level& level = levels_[i];
      const bool innermost = i + 1 == levels_.size();
      out += '/';
      out +=
          level.isObject ? escapePointerToken(level.key) : std::to_string(level.index + (innermost ? 1 : 0));
    }
    return out;
  }

 private:
  struct Level {
    bool isObject = true;
    std::set<std::string> keys;
    std::string key;  // objects: the key being read
    long index = -1;  // arrays: the element being read
  };
  void beginValue() {
    if (!levels_.empty() && !levels_.back().isObject) ++levels_.back().index;
  }
  std::string pointer() const {
    std::string out;
    for (const auto& level : levels_) {
      out += '/';
      out += level.isObject ? escapePointerToken(level.key) : std::to_string(level.index);
    }
    return out;
  }
  std::vector<Level> levels_;
  std::optional<std::string> duplicate_;
};

// nlohmann's message without its prefix: "[json.exception.parse_error.101] parse error at line 1,
// column 5: syntax error ..." -> "syntax error ...", "[json.exception.out_of_range.406] number
// overflow ..." -> "number overflow ...".
std::string parseErrorReason(const char* what) {
  std::string_view text(what);
  if (const auto bracket = text.find("] "); bracket != std::string_view::npos)
    text.remove_prefix(bracket + 2);
  if (const auto column = text.find("column "); column != std::string_view::npos) {
    if (const auto colon = text.find(": ", column); colon != std::string_view::npos)
      text.remove_prefix(colon + 2);
  }
  return std::string(text);
}

Result<Json> parseJson(std::string_view text, std::string_view origin) {
  DuplicateKeyFinder finder;
  auto callback = [&finder](int depth, Json::parse_event_t event, Json& parsed) {
    return finder(depth, event, parsed);
  };
  try {
    Json json = Json::parse(text.begin(), text.end(), callback, true, false);
    if (finder.duplicate())
      return fail(Errc::Config,
                  fmt::format("{}: {}: duplicate key (given twice)", origin, *finder.duplicate()));
    return json;
  } catch (const Json::out_of_range& e) {
    // nlohmann refuses a number beyond a double's range ("1e999") while reading it.
    return fail(Errc::Config, fmt::format("{}: {}: must be a finite number ({})", origin,
                                          finder.pointerOfValueBeingRead(), parseErrorReason(e.what())));
  } catch (const Json::parse_error& e) {
    const std::size_t at = e.byte == 0 ? 0 : std::min<std::size_t>(e.byte - 1, text.size());
    const std::string_view before = text.substr(0, at);
    const std::size_t line = 1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
    const auto lastNewline = before.rfind('\n');
    const std::size_t column = lastNewline == std::string_view::npos ? at + 1 : at - lastNewline;
    return fail(Errc::Config, fmt::format("{}: malformed JSON at line {}, column {} (byte {}): {}", origin,
                                          line, column, e.byte, parseErrorReason(e.what())));
  }
}

Status checkFormatAndVersion(ObjectReader& root) {
  Problems& problems = root.problems();
  const Json* format = root.get("format", false);
  if (format == nullptr) {
    problems.report("/format", fmt::format("missing: not a compensation model file (it starts with "
                                           "\"format\": \"{}\")",
                                           kModelFileFormat));
  } else if (!format->is_string() || format->get_ref<const std::string&>() != kModelFileFormat) {
    problems.report("/format", fmt::format("unknown format {} (this program reads \"{}\")", format->dump(),
                                           kModelFileFormat));
  }
  const auto version = root.integer("version", true);
  if (version && *version > kModelFileVersion) {
    problems.report("/version", fmt::format("version {} is newer than this program reads (up to {}): "
                                            "read it with the starbench that wrote it, or a newer one",
                                            *version, kModelFileVersion));
  } else if (version && *version < 1) {
    problems.report("/version", fmt::format("version {} does not exist (versions start at 1)", *version));
  }
  if (problems.any()) return tl::unexpected(problems.first());
  return {};
}

void readAmplitudeAndPhase(ObjectReader& h, double a, double b) {
  const double amplitude = std::hypot(a, b);
  if (const auto given = h.number("amplitude_px", false);
      given && std::abs(*given - amplitude) > kDerivedTolerancePx) {
    h.problems().report(h.pointerOf("amplitude_px"),
                        fmt::format("{} disagrees with hypot(cos_px, sin_px) = {}", *given, amplitude));
  }
  // phi = atan2(a, b): a = A sin(phi), b = A cos(phi); compared as points, so no wrap of the angle
  // matters and any phase of a zero amplitude agrees.
  if (const auto phase = h.number("phase_rad", false);
      phase && (std::abs(amplitude * std::sin(*phase) - a) > kDerivedTolerancePx ||
                std::abs(amplitude * std::cos(*phase) - b) > kDerivedTolerancePx)) {
    h.problems().report(h.pointerOf("phase_rad"), fmt::format("{} disagrees with atan2(cos_px, sin_px) = {}",
                                                              *phase, std::atan2(a, b)));
  }
}

AxisCompensationModel readAxis(ObjectReader& root, std::string_view name) {
  Problems& problems = root.problems();
  ObjectReader axis = root.object(name, true);
  AxisCompensationModel out;
  out.kind = choice<ModelKind>(axis, "kind", {{"sine", ModelKind::Sine}, {"harmonics", ModelKind::Harmonics}})
                 .value_or(ModelKind::Sine);
  out.sourceSequence = axis.text("source_sequence", false);
  out.model.offsetPx = axis.number("offset_px");
  out.offsetSePx = axis.nonNegative("offset_se_px", false);

  const Json* harmonics = axis.get("harmonics", true);
  const std::string listPointer = axis.pointerOf("harmonics");
  if (harmonics != nullptr && !harmonics->is_array()) {
    problems.report(listPointer, "must be an array of harmonics");
  } else if (harmonics != nullptr) {
    const std::size_t count = harmonics->size();
    if (out.kind == ModelKind::Sine && count != 1) {
      problems.report(listPointer, fmt::format("a sine model has exactly one harmonic, not {}", count));
    } else if (count < 1 || count > static_cast<std::size_t>(analysis::kMaxHarmonics)) {
      problems.report(listPointer,
                      fmt::format("{} harmonics: must be 1 to {}", count, analysis::kMaxHarmonics));
    }
    for (std::size_t i = 0; i < count && !problems.any(); ++i) {
      ObjectReader h(problems, &(*harmonics)[i], listPointer + "/" + std::to_string(i));
      if (const auto k = h.integer("k", true); k && *k != static_cast<std::int64_t>(i + 1)) {
        problems.report(
            h.pointerOf("k"),
            fmt::format("is {}: harmonics are listed in order, k = 1, 2, ... (expected {})", *k, i + 1));
      }
      const double a = h.number("cos_px");
      const double b = h.number("sin_px");
      readAmplitudeAndPhase(h, a, b);
      const bool hasSe = h.present("amplitude_se_px") || h.present("phase_se_rad");
      const auto amplitudeSe = h.nonNegative("amplitude_se_px", hasSe);
      const auto phaseSe = h.nonNegative("phase_se_rad", hasSe);
      // Standard errors are known for every harmonic or for none (they come from one fit).
      if (i > 0 && hasSe != !out.harmonicSe.empty()) {
        problems.report(h.pointer(),
                        hasSe ? "has standard errors, the first harmonic has none: all or none"
                              : "has no standard errors, the first harmonic has them: all or none");
      }
      if (hasSe) out.harmonicSe.push_back({amplitudeSe.value_or(0.0), phaseSe.value_or(0.0)});
      out.model.cosPx.push_back(a);
      out.model.sinPx.push_back(b);
      h.finish();
    }
    if (!problems.any() && out.model.maxAbsSlope() >= 1.0) {
      problems.report(listPointer,
                      fmt::format("the model's slope bound sum_k 2 pi k A_k = {:.4f} is not below 1: "
                                  "measured = true + delta(true) cannot be inverted",
                                  out.model.maxAbsSlope()));
    }
  }
  axis.finish();
  return out;
}

void readValidity(ObjectReader& root, ModelValidity& out) {
  Problems& problems = root.problems();
  ObjectReader valid = root.object("valid_for", true);
  {
    ObjectReader sensor = valid.object("sensor", true);
    out.sensorModel = sensor.text("model", true);
    out.sensorSerial = sensor.text("serial", true);
    sensor.finish();
  }
  {
    ObjectReader field = valid.object("field", true);
    out.field.outerDeg = field.range("outer_deg", false);
    out.field.innerDeg = field.range("inner_deg", false);
    out.field.maxFieldAngleDeg = field.nonNegative("max_field_angle_deg", false);
    if (out.field.maxFieldAngleDeg && *out.field.maxFieldAngleDeg >= 90.0)
      problems.report(field.pointerOf("max_field_angle_deg"), "must be below 90 deg");
    if (!problems.any() && !out.field.outerDeg && !out.field.innerDeg && !out.field.maxFieldAngleDeg)
      problems.report(field.pointer(),
                      "states no region: give outer_deg and inner_deg, max_field_angle_deg, or both");
    field.finish();
  }
  {
    ObjectReader star = valid.object("star", true);
    out.starMagnitude = star.number("magnitude");
    if (const Json* band = star.get("band_nm", true); band != nullptr) {
      const auto pair = star.finitePair(*band, star.pointerOf("band_nm"));
      if (pair && !(pair->first > 0.0 && pair->first < pair->second))
        problems.report(star.pointerOf("band_nm"), "must be [shortest, longest] with 0 < shortest < longest");
      if (pair) std::tie(out.bandMinNm, out.bandMaxNm) = *pair;
    }
    star.finish();
  }
  valid.finish();
}

bool isDigits(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

int digitsValue(std::string_view text) {
  int v = 0;
  for (const char c : text) v = v * 10 + (c - '0');
  return v;
}

// YYYY-MM-DDTHH:MM:SS[.fraction]Z, the form the store writes.
bool isUtcTimestamp(std::string_view t) {
  if (t.size() < 20 || t.back() != 'Z' || t[4] != '-' || t[7] != '-' || t[10] != 'T' || t[13] != ':' ||
      t[16] != ':')
    return false;
  const std::array<std::string_view, 6> fields{t.substr(0, 4),  t.substr(5, 2),  t.substr(8, 2),
                                               t.substr(11, 2), t.substr(14, 2), t.substr(17, 2)};
  if (!std::all_of(fields.begin(), fields.end(), isDigits)) return false;
  const std::string_view rest = t.substr(19, t.size() - 20);
  if (!rest.empty() && (rest.front() != '.' || !isDigits(rest.substr(1)))) return false;
  const int month = digitsValue(fields[1]);
  const int day = digitsValue(fields[2]);
  return month >= 1 && month <= 12 && day >= 1 && day <= 31 && digitsValue(fields[3]) < 24 &&
         digitsValue(fields[4]) < 60 && digitsValue(fields[5]) <= 60;
}

bool isSha256Hex(std::string_view text) {
  return text.size() == 64 && std::all_of(text.begin(), text.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

void readSource(ObjectReader& root, ModelSource& out) {
  Problems& problems = root.problems();
  ObjectReader source = root.object("source", true);
  const auto session = source.integer("session", true);
  if (session && *session < 1)
    problems.report(source.pointerOf("session"), "must be a session number (1 or more)");
  out.session = session.value_or(0);
  out.sessionUuid = source.text("session_uuid", false);
  for (const auto& [key, target] :
       {std::pair{"campaign_sha256", &out.campaignSha256}, std::pair{"bench_sha256", &out.benchSha256}}) {
    *target = source.text(key, true);
    if (!problems.any() && !isSha256Hex(*target))
      problems.report(source.pointerOf(key), "must be a SHA-256 in 64 lowercase hexadecimal digits");
  }
  out.createdUtc = source.text("created_utc", true);
  if (!problems.any() && !isUtcTimestamp(out.createdUtc))
    problems.report(
        source.pointerOf("created_utc"),
        fmt::format("'{}' is not an ISO-8601 UTC time such as 2025-03-14T09:26:53Z", out.createdUtc));
  out.programVersion = source.text("program_version", true);
  source.finish();
}

void readAnalysis(ObjectReader& root, ModelAnalysisOptions& out) {
  ObjectReader analysis = root.object("analysis", true);
  out.method = choice<analysis::TruthMethod>(analysis, "method",
                                             {{"optics", analysis::TruthMethod::Optics},
                                              {"linear", analysis::TruthMethod::LinearFit},
                                              {"joint", analysis::TruthMethod::LinearJointFit}})
                   .value_or(analysis::TruthMethod::Optics);
  const auto harmonics = analysis.integer("harmonics", true);
  if (harmonics && (*harmonics < 0 || *harmonics > analysis::kMaxHarmonics))
    analysis.problems().report(analysis.pointerOf("harmonics"),
                               fmt::format("{} must be 0 (sine) to {}", *harmonics, analysis::kMaxHarmonics));
  out.harmonics =
      static_cast<int>(std::clamp<std::int64_t>(harmonics.value_or(0), 0, analysis::kMaxHarmonics));
  analysis.finish();
}

// The bounds BenchGeometry::create holds a geometry to, checked here so that the error names the key.
void checkCalibParam(ObjectReader& entry, analysis::CalibParam p, double value) {
  using analysis::CalibParam;
  switch (p) {
    case CalibParam::FocalLength:
      if (value <= 0.0) entry.problems().report(entry.pointerOf("value"), "a focal length must be > 0");
      break;
    case CalibParam::K1:
    case CalibParam::K2:
      if (std::abs(value) > 1.0) entry.problems().report(entry.pointerOf("value"), "|k| must be <= 1");
      break;
    case CalibParam::MountX:
    case CalibParam::MountY:
    case CalibParam::MountZ:
    case CalibParam::CollimatorAzimuth:
    case CalibParam::CollimatorElevation:
      if (std::abs(value) > kMaxSmallAngleDeg)
        entry.problems().report(entry.pointerOf("value"), "a small angle: |value| must be <= 5 deg");
      break;
    case CalibParam::PrincipalX:
    case CalibParam::PrincipalY:
      break;
  }
}

std::optional<analysis::AngleComponents> readComponents(ObjectReader& accuracy, std::string_view key) {
  if (!accuracy.present(key)) return std::nullopt;
  ObjectReader c = accuracy.object(key, true);
  analysis::AngleComponents out;
  out.xArcsec = c.nonNegative("x", true).value_or(0.0);
  out.yArcsec = c.nonNegative("y", true).value_or(0.0);
  out.totalArcsec = c.nonNegative("total", true).value_or(0.0);
  c.finish();
  return out;
}

std::optional<ModelCalibration> readCalibration(ObjectReader& root) {
  if (!root.present("calibration")) return std::nullopt;
  ObjectReader calibration = root.object("calibration", true);
  ModelCalibration out;
  out.sourceSequence = calibration.text("source_sequence", false);
  ObjectReader parameters = calibration.object("parameters", true);
  for (std::size_t i = 0; i < analysis::kCalibParamCount; ++i) {
    const auto p = calibParamAt(i);
    ObjectReader entry = parameters.object(analysis::calibParamName(p), true);
    out.parameters[i].value = entry.number("value");
    out.parameters[i].standardError = entry.nonNegative("se", false);
    checkCalibParam(entry, p, out.parameters[i].value);
    entry.finish();
  }
  parameters.finish();
  out.rmsResidualPx = calibration.nonNegative("rms_residual_px", false);
  if (calibration.present("accuracy_arcsec")) {
    ObjectReader accuracy = calibration.object("accuracy_arcsec", true);
    out.accuracyBeforeArcsec = readComponents(accuracy, "before");
    out.accuracyAfterArcsec = readComponents(accuracy, "after");
    accuracy.finish();
  }
  calibration.finish();
  return out;
}

void readConvention(ObjectReader& root, PhaseReference& phaseReference) {
  ObjectReader convention = root.object("convention", true);
  const std::string origin = convention.text("subpixel_origin", true);
  if (!convention.problems().any() && origin != kPixelCentre)
    convention.problems().report(convention.pointerOf("subpixel_origin"),
                                 fmt::format("'{}': version 1 knows only \"{}\" (pixel centres at integer "
                                             "coordinates)",
                                             origin, kPixelCentre));
  phaseReference = choice<PhaseReference>(convention, "phase_reference",
                                          {{"estimated_position", PhaseReference::EstimatedPosition},
                                           {"true_position", PhaseReference::TruePosition}})
                       .value_or(PhaseReference::EstimatedPosition);
  convention.finish();
}

std::string describeSensor(std::string_view model, std::string_view serial) {
  return fmt::format("'{}' serial '{}'", model, serial);
}

Error osError(const std::filesystem::path& path, std::string_view what, int error) {
  return Error{Errc::Io, fmt::format("{}: cannot {}: {}", path.string(), what, std::strerror(error)), 0};
}

// The temporary file's data reaches the disk before the rename makes it the model file, so a crash
// leaves the old file or the new one, never an empty one.
Status flushToDisk(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return tl::unexpected(osError(path, "be opened to flush it", errno));
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) return tl::unexpected(osError(path, "be flushed to disk", error));
  return {};
}

}  // namespace

bool operator==(const AxisCompensationModel& a, const AxisCompensationModel& b) {
  return a.kind == b.kind && a.model.offsetPx == b.model.offsetPx && a.model.cosPx == b.model.cosPx &&
         a.model.sinPx == b.model.sinPx && a.offsetSePx == b.offsetSePx && a.harmonicSe == b.harmonicSe &&
         a.sourceSequence == b.sourceSequence;
}

bool operator==(const ModelCalibration& a, const ModelCalibration& b) {
  return a.parameters == b.parameters && a.sourceSequence == b.sourceSequence &&
         a.rmsResidualPx == b.rmsResidualPx &&
         sameComponents(a.accuracyBeforeArcsec, b.accuracyBeforeArcsec) &&
         sameComponents(a.accuracyAfterArcsec, b.accuracyAfterArcsec);
}

AxisCompensationModel axisModelFromSine(const analysis::SineFit& fit, std::string sourceSequence) {
  AxisCompensationModel out;
  out.kind = ModelKind::Sine;
  out.model = analysis::HarmonicModel::fromSine(fit.model);
  out.offsetSePx = fit.offsetSePx;
  out.harmonicSe = {{fit.amplitudeSePx, fit.phaseSeRad}};
  out.sourceSequence = std::move(sourceSequence);
  return out;
}

AxisCompensationModel axisModelFromHarmonics(const analysis::HarmonicFit& fit, std::string sourceSequence) {
  AxisCompensationModel out;
  out.kind = ModelKind::Harmonics;
  out.model = fit.model;
  out.offsetSePx = fit.offsetSePx;
  for (const auto& term : fit.terms) out.harmonicSe.push_back({term.amplitudeSePx, term.phaseSeRad});
  out.sourceSequence = std::move(sourceSequence);
  return out;
}

ModelCalibration modelCalibrationFrom(const analysis::CalibrationResult& result, std::string sourceSequence) {
  ModelCalibration out;
  for (std::size_t i = 0; i < analysis::kCalibParamCount; ++i) {
    const auto p = calibParamAt(i);
    out.parameters[i].value = result.value(p);
    if (std::find(result.fitted.begin(), result.fitted.end(), p) != result.fitted.end())
      out.parameters[i].standardError = result.standardError(p);
  }
  out.sourceSequence = std::move(sourceSequence);
  out.rmsResidualPx = result.rmsResidualPx;
  return out;
}

analysis::ScurveModels scurveModels(const CompensationModelFile& file) {
  return analysis::ScurveModels{file.x.model, file.y.model};
}

std::string toJson(const CompensationModelFile& model) {
  Json j;
  j["format"] = kModelFileFormat;
  j["version"] = kModelFileVersion;
  j["convention"]["subpixel_origin"] = kPixelCentre;
  j["convention"]["phase_reference"] = phaseReferenceName(model.phaseReference);
  j["x"] = axisJson(model.x);
  j["y"] = axisJson(model.y);
  Json& valid = j["valid_for"];
  valid["sensor"]["model"] = model.validFor.sensorModel;
  valid["sensor"]["serial"] = model.validFor.sensorSerial;
  valid["field"] = fieldJson(model.validFor.field);
  valid["star"]["magnitude"] = model.validFor.starMagnitude;
  valid["star"]["band_nm"] = Json::array({model.validFor.bandMinNm, model.validFor.bandMaxNm});
  Json& source = j["source"];
  source["session"] = model.source.session;
  if (!model.source.sessionUuid.empty()) source["session_uuid"] = model.source.sessionUuid;
  source["campaign_sha256"] = model.source.campaignSha256;
  source["bench_sha256"] = model.source.benchSha256;
  source["created_utc"] = model.source.createdUtc;
  source["program_version"] = model.source.programVersion;
  j["analysis"]["method"] = analysis::truthMethodName(model.analysis.method);
  j["analysis"]["harmonics"] = model.analysis.harmonics;
  if (model.calibration) j["calibration"] = calibrationJson(*model.calibration);
  if (!model.notes.empty()) j["notes"] = model.notes;
  return j.dump(2) + "\n";
}

Result<CompensationModelFile> parseModelFile(std::string_view text, std::string_view origin) {
  auto json = parseJson(text, origin);
  if (!json) return tl::unexpected(json.error());
  Problems problems(origin);
  ObjectReader root(problems, &*json, "");
  // Before any other key: a newer version may have keys this one does not know.
  if (auto status = checkFormatAndVersion(root); !status) return tl::unexpected(status.error());
  CompensationModelFile out;
  readConvention(root, out.phaseReference);
  out.x = readAxis(root, "x");
  out.y = readAxis(root, "y");
  readValidity(root, out.validFor);
  readSource(root, out.source);
  readAnalysis(root, out.analysis);
  out.calibration = readCalibration(root);
  out.notes = root.text("notes", false);
  root.finish();
  if (problems.any()) return tl::unexpected(problems.first());
  return out;
}

Status writeModelFile(const std::filesystem::path& path, const CompensationModelFile& model) {
  const std::string text = toJson(model);
  if (auto back = parseModelFile(text, path.string()); !back)
    return fail(back.error().code, back.error().message + " (not written)");

  const std::filesystem::path directory = path.has_parent_path() ? path.parent_path() : ".";
  const std::string stem = fmt::format(".{}.tmp-{}", path.filename().string(), ::getpid());
  std::filesystem::path temporary;
  for (int n = 0;; ++n) {
    temporary = directory / fmt::format("{}-{}", stem, n);
    std::error_code ec;
    if (!std::filesystem::exists(std::filesystem::symlink_status(temporary, ec))) break;
    if (n == 100) return fail(Errc::Io, fmt::format("{}: no free temporary name beside it", path.string()));
  }
  auto removeTemporary = [&temporary] {
    std::error_code ec;
    std::filesystem::remove(temporary, ec);
  };
  {
    auto file = WriteFile::open(temporary, WriteMode::CreateNew);
    if (!file) return tl::unexpected(file.error());
    auto status = file->write(text).and_then([&file] { return file->close(); });
    if (!status) {
      removeTemporary();
      return status;
    }
  }
  if (auto status = flushToDisk(temporary, O_RDONLY | O_NOFOLLOW); !status) {
    removeTemporary();
    return status;
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    removeTemporary();
    return tl::unexpected(osError(path, "be replaced", error));
  }
  // The rename itself is durable once the directory is.
  return flushToDisk(directory, O_RDONLY | O_DIRECTORY);
}

Result<CompensationModelFile> readModelFile(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status))
    return fail(Errc::NotFound, fmt::format("{}: no such model file", path.string()));
  if (!std::filesystem::is_regular_file(status))
    return fail(Errc::Io, fmt::format("{}: not a regular file", path.string()));
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return fail(Errc::Io, fmt::format("{}: cannot be read: {}", path.string(), ec.message()));
  if (size > kMaxFileBytes)
    return fail(Errc::Io, fmt::format("{}: {} bytes is too large for a model file (at most {})",
                                      path.string(), size, kMaxFileBytes));
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) return fail(Errc::Io, fmt::format("{}: cannot be read", path.string()));
  return parseModelFile(text.str(), path.string());
}

Status checkModelApplies(const CompensationModelFile& model, std::string_view sensorModel,
                         std::string_view sensorSerial) {
  if (model.validFor.sensorModel == sensorModel && model.validFor.sensorSerial == sensorSerial) return {};
  return fail(Errc::InvalidArgument,
              fmt::format("the compensation model was made for sensor {}, not for this session's sensor {}",
                          describeSensor(model.validFor.sensorModel, model.validFor.sensorSerial),
                          describeSensor(sensorModel, sensorSerial)));
}

}  // namespace sb::db
