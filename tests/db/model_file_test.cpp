// The compensation model file: models fitted from chosen coefficients survive a write and a read
// to the last bit and compensate alike, the documented example parses, and each kind of bad input
// is refused with one message naming the file and the key.

#include "db/model_file.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/calibration.h"
#include "analysis/compensation.h"
#include "analysis/random.h"
#include "db/db_test_support.h"

namespace sb::db {
namespace {

using analysis::HarmonicModel;

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// delta(x) sampled at n sub-pixel positions across one pixel, plus seeded normal noise.
struct Samples {
  std::vector<double> x;
  std::vector<double> delta;
};

Samples sampleModel(const HarmonicModel& truth, double noisePx, std::uint64_t seed) {
  analysis::Random random(seed);
  Samples s;
  for (int i = 0; i < 150; ++i) {
    const double x = (i + 0.5) / 150.0;
    s.x.push_back(x);
    s.delta.push_back(truth.valueAt(x) + (noisePx > 0.0 ? random.normal(0.0, noisePx) : 0.0));
  }
  return s;
}

HarmonicModel chosenX() {
  HarmonicModel m;
  m.offsetPx = 0.0021;
  m.cosPx = {0.0412, 0.0031, -0.0008};
  m.sinPx = {-0.0538, 0.0017, 0.0005};
  return m;
}

analysis::SineModel chosenY() {
  return analysis::SineModel{0.061, 2.4984, -0.0013};
}

AxisCompensationModel fittedX(double noisePx) {
  const auto s = sampleModel(chosenX(), noisePx, 11);
  const auto fit = analysis::fitHarmonics(s.x, s.delta, 3);
  EXPECT_TRUE(fit) << fit.error().message;
  return axisModelFromHarmonics(*fit, "center-x");
}

AxisCompensationModel fittedY(double noisePx) {
  const auto s = sampleModel(HarmonicModel::fromSine(chosenY()), noisePx, 12);
  const auto fit = analysis::fitSine(s.x, s.delta);
  EXPECT_TRUE(fit) << fit.error().message;
  return axisModelFromSine(*fit, "center-y");
}

// A grid from chosen optics with a little deterministic centroid noise, fitted with the tilts and
// the collimator held: both fitted and held parameters end up in the file.
ModelCalibration fittedCalibration() {
  auto truth = analysis::BenchGeometryParams::paperDefaults();
  truth.principalXPx = 512.3;
  truth.principalYPx = 510.8;
  truth.distortion.k1 = -0.012;
  truth.mountZDeg = 0.153;
  const auto geometry = analysis::BenchGeometry::create(truth);
  EXPECT_TRUE(geometry);
  auto records = analysis::gridRecordsFromGeometry(*geometry, *analysis::squareGrid(8.0, 2.0));
  EXPECT_TRUE(records);
  for (std::size_t i = 0; i < records->size(); ++i) {
    (*records)[i].xPx += 0.01 * std::sin(1.3 * static_cast<double>(i));
    (*records)[i].yPx += 0.01 * std::cos(0.7 * static_cast<double>(i));
  }
  analysis::CalibrationOptions options;
  options.parametrisation = analysis::Parametrisation::PrincipalPointAndRoll;
  const auto result = analysis::calibrate(*records, options);
  EXPECT_TRUE(result && result->usable) << (result ? result->reason : result.error().message);
  auto calibration = modelCalibrationFrom(*result, "grid");
  calibration.accuracyBeforeArcsec = analysis::AngleComponents{3.1, 2.7, 4.1};
  calibration.accuracyAfterArcsec = analysis::AngleComponents{2.0, 1.9, 2.8};
  return calibration;
}

CompensationModelFile exampleModel() {
  CompensationModelFile m;
  m.phaseReference = PhaseReference::EstimatedPosition;
  m.x = fittedX(0.002);
  m.y = fittedY(0.002);
  m.validFor.sensorModel = "ST-1024";
  m.validFor.sensorSerial = "SN-0042";
  m.validFor.field.outerDeg = AngleRangeDeg{-0.5, 0.5};
  m.validFor.field.maxFieldAngleDeg = 1.0;
  m.validFor.starMagnitude = 4.0;
  m.validFor.bandMinNm = 560.0;
  m.validFor.bandMaxNm = 820.0;
  m.source.session = 12;
  m.source.campaignSha256 = std::string(64, 'a');
  m.source.benchSha256 = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
  m.source.createdUtc = "2025-03-14T09:26:53.120Z";
  m.source.programVersion = "0.8.0";
  m.analysis.method = analysis::TruthMethod::Optics;
  m.analysis.harmonics = 3;
  m.calibration = fittedCalibration();
  m.notes = "centre models";
  return m;
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::filesystem::path sourceDir() {
  // STARBENCH_SOURCE_DIR under ctest; otherwise this file's own location.
  const char* dir = std::getenv("STARBENCH_SOURCE_DIR");
  return dir && *dir ? std::filesystem::path(dir)
                     : std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
}

// The first ```json block of docs/model-file.md, as a reader of the doc would copy it.
std::string docExample() {
  const std::string doc = readText(sourceDir() / "docs" / "model-file.md");
  const std::string fence = "```json\n";
  const auto begin = doc.find(fence);
  EXPECT_NE(begin, std::string::npos) << "docs/model-file.md has no ```json example";
  const auto end = doc.find("```", begin + fence.size());
  return doc.substr(begin + fence.size(), end - begin - fence.size());
}

// `text` with its one occurrence of `from` replaced.
std::string replaced(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the text";
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' more than once";
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

std::string parseError(const std::string& text) {
  const auto parsed = parseModelFile(text, "model.json");
  EXPECT_FALSE(parsed);
  if (parsed) return "parsed";
  EXPECT_EQ(parsed.error().code, Errc::Config);
  return parsed.error().message;
}

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

void expectSameBits(const HarmonicModel& a, const HarmonicModel& b) {
  EXPECT_EQ(bits(a.offsetPx), bits(b.offsetPx));
  ASSERT_EQ(a.cosPx.size(), b.cosPx.size());
  ASSERT_EQ(a.sinPx.size(), b.sinPx.size());
  for (std::size_t k = 0; k < a.cosPx.size(); ++k) {
    EXPECT_EQ(bits(a.cosPx[k]), bits(b.cosPx[k])) << "cos, k = " << k + 1;
    EXPECT_EQ(bits(a.sinPx[k]), bits(b.sinPx[k])) << "sin, k = " << k + 1;
  }
}

TEST(ModelFile, RoundTripsToTheLastBit) {
  testing::TempDir dir;
  auto model = exampleModel();
  // Values whose decimal form is awkward: the file must still give back the same doubles.
  model.x.model.offsetPx = -0.0;
  model.y.model.offsetPx = 0.1 + 0.2;
  model.y.offsetSePx = std::numeric_limits<double>::denorm_min();
  model.validFor.starMagnitude = 1.0 / 3.0;
  const auto path = dir.file("model.json");
  ASSERT_TRUE(writeModelFile(path, model));

  const auto back = readModelFile(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, model);
  expectSameBits(back->x.model, model.x.model);
  expectSameBits(back->y.model, model.y.model);
  EXPECT_TRUE(std::signbit(back->x.model.offsetPx));
  EXPECT_EQ(bits(*back->y.offsetSePx), bits(*model.y.offsetSePx));
  EXPECT_EQ(toJson(*back), readText(path));
  // Nothing left beside the file (the temporary was renamed).
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(ModelFile, KeepsFittedAndHeldCalibrationParametersApart) {
  const auto model = exampleModel();
  ASSERT_TRUE(model.calibration);
  const auto& c = *model.calibration;
  EXPECT_TRUE(c[analysis::CalibParam::FocalLength].standardError);
  EXPECT_GT(*c[analysis::CalibParam::FocalLength].standardError, 0.0);
  EXPECT_TRUE(c[analysis::CalibParam::MountZ].standardError);
  EXPECT_FALSE(c[analysis::CalibParam::MountX].standardError);  // held by PrincipalPointAndRoll
  EXPECT_NEAR(c[analysis::CalibParam::MountZ].value, 0.153, 1e-3);

  const auto text = toJson(model);
  EXPECT_NE(text.find("\"mount_x_deg\": {\n        \"value\": 0.0\n      }"), std::string::npos) << text;
  const auto back = parseModelFile(text, "model.json");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->calibration, model.calibration);
}

TEST(ModelFile, WritesTheDocumentedKeyOrder) {
  const auto text = toJson(exampleModel());
  EXPECT_EQ(
      text.rfind("{\n  \"format\": \"starbench-compensation-model\",\n  \"version\": 1,\n  \"convention\": {",
                 0),
      0u)
      << text;
  EXPECT_EQ(text.back(), '\n');
  EXPECT_LT(text.find("\"cos_px\""), text.find("\"sin_px\""));
  EXPECT_LT(text.find("\"x\""), text.find("\"y\""));
  EXPECT_LT(text.find("\"valid_for\""), text.find("\"calibration\""));
}

TEST(ModelFile, TheDocumentedExampleParses) {
  const auto parsed = parseModelFile(docExample(), "docs/model-file.md");
  ASSERT_TRUE(parsed) << parsed.error().message;
  EXPECT_EQ(parsed->phaseReference, PhaseReference::EstimatedPosition);
  EXPECT_EQ(parsed->x.kind, ModelKind::Harmonics);
  ASSERT_EQ(parsed->x.model.harmonics(), 2);
  EXPECT_EQ(parsed->x.model.offsetPx, 0.0021);
  EXPECT_EQ(parsed->x.model.cosPx[1], 0.0031);
  EXPECT_EQ(parsed->x.model.sinPx[0], -0.0538);
  ASSERT_EQ(parsed->x.harmonicSe.size(), 2u);
  EXPECT_EQ(parsed->x.harmonicSe[1].phaseRad, 0.17);
  EXPECT_EQ(parsed->y.kind, ModelKind::Sine);
  EXPECT_TRUE(parsed->y.harmonicSe.empty());
  EXPECT_FALSE(parsed->y.offsetSePx);
  EXPECT_EQ(parsed->validFor.sensorSerial, "SN-0042");
  EXPECT_EQ(parsed->validFor.bandMaxNm, 820.0);
  EXPECT_EQ(parsed->source.session, 12);
  EXPECT_EQ(parsed->analysis.harmonics, 2);
  ASSERT_TRUE(parsed->calibration);
  EXPECT_EQ((*parsed->calibration)[analysis::CalibParam::FocalLength].value, 2903.71);
  EXPECT_FALSE((*parsed->calibration)[analysis::CalibParam::K2].standardError);
  ASSERT_TRUE(parsed->calibration->accuracyAfterArcsec);
  EXPECT_EQ(parsed->calibration->accuracyAfterArcsec->totalArcsec, 2.8);
  // Its derived amplitude and phase are the coefficients' own.
  EXPECT_NEAR(std::hypot(0.0412, -0.0538), 0.0677634, 1e-7);
}

TEST(ModelFile, RefusesNonFiniteAndNonNumericValues) {
  const auto text = docExample();
  EXPECT_EQ(parseError(replaced(text, "\"cos_px\": 0.0031", "\"cos_px\": 1e999")),
            "model.json: /x/harmonics/1/cos_px: must be a finite number (number overflow parsing '1e999')");
  EXPECT_EQ(
      parseError(replaced(text, "\"band_nm\": [560, 820]", "\"band_nm\": [560, -1e400]")),
      "model.json: /valid_for/star/band_nm/1: must be a finite number (number overflow parsing '-1e400')");
  EXPECT_EQ(parseError(replaced(text, "\"offset_px\": -0.0013", "\"offset_px\": \"-0.0013\"")),
            "model.json: /y/offset_px: must be a finite number");
  EXPECT_EQ(parseError(replaced(text, "\"band_nm\": [560, 820]", "\"band_nm\": [560, null]")),
            "model.json: /valid_for/star/band_nm/1: must be a finite number");
  EXPECT_EQ(parseError(replaced(text, "\"amplitude_se_px\": 0.0006,\n        \"phase_se_rad\": 0.009",
                                "\"amplitude_se_px\": -0.0006,\n        \"phase_se_rad\": 0.009")),
            "model.json: /x/harmonics/0/amplitude_se_px: must be >= 0, not -0.0006");
}

TEST(ModelFile, RefusesAnotherFormatAndANewerVersion) {
  const auto text = docExample();
  EXPECT_EQ(
      parseError(replaced(text, "\"format\": \"starbench-compensation-model\"", "\"format\": \"other\"")),
      "model.json: /format: unknown format \"other\" (this program reads \"starbench-compensation-model\")");
  EXPECT_NE(
      parseError("{\"version\": 1}").find("model.json: /format: missing: not a compensation model file"),
      std::string::npos);
  // A newer file's new keys do not hide the real reason.
  const auto newer = replaced(text, "\"version\": 1,", "\"version\": 2,\n  \"distortion_map\": [],");
  EXPECT_EQ(parseError(newer).rfind(
                "model.json: /version: version 2 is newer than this program reads (up to 1)", 0),
            0u)
      << parseError(newer);
  EXPECT_EQ(parseError(replaced(text, "\"version\": 1,", "\"version\": 0,")),
            "model.json: /version: version 0 does not exist (versions start at 1)");
  EXPECT_EQ(parseError(replaced(text, "\"version\": 1,", "\"version\": 1.5,")),
            "model.json: /version: must be an integer");
}

TEST(ModelFile, RefusesMissingAndUnknownKeys) {
  const auto text = docExample();
  EXPECT_EQ(parseError(replaced(text, "{\"model\": \"ST-1024\", \"serial\": \"SN-0042\"}",
                                "{\"model\": \"ST-1024\"}")),
            "model.json: /valid_for/sensor/serial: missing (a required key)");
  EXPECT_EQ(parseError(replaced(text, "\"magnitude\": 4.0,", "\"magnitude\": 4.0, \"gain\": 2,")),
            "model.json: /valid_for/star/gain: unknown key (not part of format version 1)");
  EXPECT_EQ(parseError(replaced(text, "\"cos_px\": 0.0412", "\"cos_pxx\": 0.0412")),
            "model.json: /x/harmonics/0/cos_px: missing (a required key)");
  EXPECT_EQ(parseError(replaced(text, "\"k2\": {\"value\": 0.0},\n", "")),
            "model.json: /calibration/parameters/k2: missing (a required key)");
  EXPECT_EQ(parseError(replaced(text, "\"kind\": \"sine\"", "\"kind\": \"spline\"")),
            "model.json: /y/kind: 'spline' is not one of sine, harmonics");
  EXPECT_EQ(
      parseError(replaced(text,
                          "\"field\": {\"outer_deg\": [-0.5, 0.5], \"inner_deg\": [-0.5, 0.5], "
                          "\"max_field_angle_deg\": 1.0}",
                          "\"field\": {}")),
      "model.json: /valid_for/field: states no region: give outer_deg and inner_deg, max_field_angle_deg, "
      "or both");
  EXPECT_EQ(parseError("[1, 2]"), "model.json: must be a JSON object");
}

TEST(ModelFile, RefusesHarmonicCountsAndMismatchedLists) {
  auto model = exampleModel();
  model.x.model.cosPx.assign(33, 1e-5);
  model.x.model.sinPx.assign(33, 1e-5);
  model.x.harmonicSe.clear();
  EXPECT_EQ(parseError(toJson(model)), "model.json: /x/harmonics: 33 harmonics: must be 1 to 32");

  const auto text = docExample();
  EXPECT_EQ(parseError(replaced(text, "\"kind\": \"harmonics\"", "\"kind\": \"sine\"")),
            "model.json: /x/harmonics: a sine model has exactly one harmonic, not 2");
  EXPECT_EQ(parseError(replaced(text, "\"k\": 2,", "\"k\": 3,")),
            "model.json: /x/harmonics/1/k: is 3: harmonics are listed in order, k = 1, 2, ... (expected 2)");
}

TEST(ModelFile, RefusesStandardErrorsOnSomeHarmonicsOnly) {
  const auto text = docExample();
  const auto partial =
      replaced(text, ",\n        \"amplitude_se_px\": 0.0006,\n        \"phase_se_rad\": 0.17\n", "\n");
  EXPECT_EQ(parseError(partial),
            "model.json: /x/harmonics/1: has no standard errors, the first harmonic has them: all or none");
  EXPECT_EQ(parseError(replaced(text, "\"phase_se_rad\": 0.17", "\"phase_se\": 0.17")),
            "model.json: /x/harmonics/1/phase_se_rad: missing (a required key)");
}

TEST(ModelFile, RefusesDerivedValuesThatContradictTheCoefficients) {
  const auto text = docExample();
  EXPECT_EQ(parseError(replaced(text, "\"amplitude_px\": 0.0677634", "\"amplitude_px\": 0.07")).substr(0, 94),
            "model.json: /x/harmonics/0/amplitude_px: 0.07 disagrees with hypot(cos_px, sin_px) = "
            "0.0677634");
  EXPECT_NE(parseError(replaced(text, "\"phase_rad\": 2.4880565", "\"phase_rad\": -2.4880565"))
                .find("model.json: /x/harmonics/0/phase_rad: -2.4880565 disagrees with atan2"),
            std::string::npos);
}

TEST(ModelFile, RefusesAModelThatCannotBeInverted) {
  const auto text = docExample();
  // 2 pi * hypot(0.16, 0.0487) > 1.
  EXPECT_NE(parseError(replaced(text, "\"cos_px\": 0.0365", "\"cos_px\": 0.16"))
                .find("model.json: /y/harmonics: the model's slope bound sum_k 2 pi k A_k = 1.05"),
            std::string::npos);
}

TEST(ModelFile, RefusesMalformedSourceAndCalibration) {
  const auto text = docExample();
  EXPECT_EQ(parseError(replaced(text, "\"campaign_sha256\": \"9f2b", "\"campaign_sha256\": \"9F2B")),
            "model.json: /source/campaign_sha256: must be a SHA-256 in 64 lowercase hexadecimal digits");
  EXPECT_EQ(parseError(replaced(text, "2025-03-14T09:26:53.120Z", "14.03.2025 09:26")),
            "model.json: /source/created_utc: '14.03.2025 09:26' is not an ISO-8601 UTC time such as "
            "2025-03-14T09:26:53Z");
  EXPECT_EQ(parseError(replaced(text, "\"session\": 12,", "\"session\": 0,")),
            "model.json: /source/session: must be a session number (1 or more)");
  EXPECT_EQ(parseError(replaced(text, "\"method\": \"optics\"", "\"method\": \"magic\"")),
            "model.json: /analysis/method: 'magic' is not one of optics, linear, joint");
  EXPECT_EQ(
      parseError(replaced(text, "\"mount_z_deg\": {\"value\": 0.153", "\"mount_z_deg\": {\"value\": 15.3")),
      "model.json: /calibration/parameters/mount_z_deg/value: a small angle: |value| must be <= 5 deg");
  EXPECT_EQ(
      parseError(
          replaced(text, "\"subpixel_origin\": \"pixel_centre\"", "\"subpixel_origin\": \"pixel_edge\"")),
      "model.json: /convention/subpixel_origin: 'pixel_edge': version 1 knows only \"pixel_centre\" (pixel "
      "centres at integer coordinates)");
}

TEST(ModelFile, MalformedJsonNamesTheLineAndByte) {
  const std::string text = "{\n  \"format\": \"starbench-compensation-model\"\n  \"version\": 1\n}\n";
  const auto message = parseError(text);
  EXPECT_EQ(message.rfind("model.json: malformed JSON at line 3, column 11 (byte 56): ", 0), 0u) << message;
  EXPECT_EQ(parseError("").rfind("model.json: malformed JSON at line 1, column 1 (byte 1): ", 0), 0u)
      << parseError("");
}

TEST(ModelFile, RefusesADuplicateKey) {
  const auto text = docExample();
  EXPECT_EQ(
      parseError(replaced(text, "\"offset_px\": 0.0021,", "\"offset_px\": 0.0021, \"offset_px\": 0.5,")),
      "model.json: /x/offset_px: duplicate key (given twice)");
  EXPECT_EQ(parseError(replaced(text, "\"k\": 2,", "\"k\": 2, \"k\": 2,")),
            "model.json: /x/harmonics/1/k: duplicate key (given twice)");
}

TEST(ModelFile, WritesNothingItCouldNotReadBack) {
  testing::TempDir dir;
  const auto path = dir.file("model.json");
  auto model = exampleModel();
  model.x.model.sinPx.pop_back();  // three cos, two sin
  auto status = writeModelFile(path, model);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.error().message,
            path.string() + ": /x/harmonics/2/sin_px: missing (a required key) (not written)");

  model = exampleModel();
  model.y.model.offsetPx = std::numeric_limits<double>::quiet_NaN();
  status = writeModelFile(path, model);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.error().message, path.string() + ": /y/offset_px: must be a finite number (not written)");

  model = exampleModel();
  model.x.harmonicSe.resize(1);
  EXPECT_FALSE(writeModelFile(path, model));
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(ModelFile, ReplacesAnExistingFileAndALinkWithoutFollowingIt) {
  testing::TempDir dir;
  const auto path = dir.file("model.json");
  const auto target = dir.file("precious.txt");
  std::ofstream(target) << "keep me\n";
  std::filesystem::create_symlink(target, path);
  const auto model = exampleModel();
  ASSERT_TRUE(writeModelFile(path, model));
  EXPECT_FALSE(std::filesystem::is_symlink(path));
  EXPECT_EQ(readText(target), "keep me\n");

  auto second = model;
  second.notes = "second";
  ASSERT_TRUE(writeModelFile(path, second));
  const auto back = readModelFile(path);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->notes, "second");
}

TEST(ModelFile, ReadErrorsNameTheFile) {
  testing::TempDir dir;
  const auto missing = readModelFile(dir.file("none.json"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
  EXPECT_EQ(missing.error().message, dir.file("none.json").string() + ": no such model file");

  std::ofstream(dir.file("broken.json")) << "{\"format\": ";
  const auto broken = readModelFile(dir.file("broken.json"));
  ASSERT_FALSE(broken);
  EXPECT_EQ(broken.error().message.rfind(dir.file("broken.json").string() + ": malformed JSON at line 1", 0),
            0u)
      << broken.error().message;

  const auto directory = readModelFile(dir.path());
  ASSERT_FALSE(directory);
  EXPECT_EQ(directory.error().message, dir.path().string() + ": not a regular file");
}

TEST(ModelFile, AppliesOnlyToItsOwnSensor) {
  const auto model = exampleModel();
  EXPECT_TRUE(checkModelApplies(model, "ST-1024", "SN-0042"));
  const auto other = checkModelApplies(model, "ST-1024", "SN-0043");
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message,
            "the compensation model was made for sensor 'ST-1024' serial 'SN-0042', not for this session's "
            "sensor 'ST-1024' serial 'SN-0043'");
  EXPECT_FALSE(checkModelApplies(model, "ST-2048", "SN-0042"));
}

// Known answer: centroids measured through chosen S-curves, compensated with the models as read
// back from a file, come back at the true positions, and to the bit as the original models give.
TEST(ModelFile, AModelReadBackCompensatesAsTheOriginal) {
  testing::TempDir dir;
  auto model = exampleModel();
  model.x = fittedX(0.0);  // noise-free: the fit is the chosen model
  model.y = fittedY(0.0);
  const auto path = dir.file("model.json");
  ASSERT_TRUE(writeModelFile(path, model));
  const auto back = readModelFile(path);
  ASSERT_TRUE(back) << back.error().message;
  const auto models = scurveModels(*back);

  const HarmonicModel truthX = chosenX();
  const HarmonicModel truthY = HarmonicModel::fromSine(chosenY());
  for (int i = 0; i < 40; ++i) {
    const double trueX = 500.0 + 0.037 * i;
    const double trueY = 511.0 - 0.029 * i;
    const double measuredX = trueX + truthX.valueAt(trueX);
    const double measuredY = trueY + truthY.valueAt(trueY);
    const auto original = analysis::compensate(model.x.model, measuredX);
    const auto readBack = analysis::compensate(models.x, measuredX);
    ASSERT_TRUE(original && readBack);
    ASSERT_TRUE(readBack->converged);
    EXPECT_EQ(bits(readBack->xPx), bits(original->xPx)) << "x at " << trueX;
    EXPECT_EQ(readBack->iterations, original->iterations);
    EXPECT_NEAR(readBack->xPx, trueX, 1e-9);

    const auto y = analysis::compensate(models.y, measuredY);
    const auto yOriginal = analysis::compensate(model.y.model, measuredY);
    ASSERT_TRUE(y && yOriginal);
    EXPECT_EQ(bits(y->xPx), bits(yOriginal->xPx)) << "y at " << trueY;
    EXPECT_NEAR(y->xPx, trueY, 1e-9);
  }
  // The contraction bound the file refuses at is the one compensate() refuses at.
  EXPECT_LT(models.x.maxAbsSlope(), 1.0);
  EXPECT_NEAR(models.y.maxAbsSlope(), kTwoPi * chosenY().amplitudePx, 1e-12);
}

}  // namespace
}  // namespace sb::db
