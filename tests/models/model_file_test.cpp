// The model file: a saved model loads back identical, and every kind of
// broken file is refused with a message naming the tensor or key at fault.
#include "lsre/models/model_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <tuple>

#include "lsre/models/safetensors.hpp"

namespace lsre::models {
namespace {

class ModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        std::filesystem::temp_directory_path() / ("lsre_model_file_test_" + std::to_string(::getpid()) + "_" +
                                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  [[nodiscard]] std::string path(const std::string& name) const { return (directory_ / name).string(); }

  static Model small_model() {
    ModelArchitecture architecture;
    architecture.channels = {4, 8};
    architecture.image_size = 16;
    architecture.embed = 16;
    architecture.deter = 8;
    architecture.stoch = 4;
    architecture.hidden = 8;
    architecture.classifier_hidden = {6};
    return random_model(ModelMetadata::with_identity_normalisation(architecture), 7);
  }

  /// Serialises `model` with its tensors edited by `edit` and its metadata JSON by `edit_metadata`.
  template <typename EditTensors, typename EditMetadata>
  std::vector<std::byte> bytes_of(const Model& model, EditTensors edit, EditMetadata edit_metadata) {
    std::vector<Float32Tensor> tensors;
    for (const TensorSpec& spec : inference_tensors(model.metadata.architecture)) {
      tensors.push_back({spec.name, spec.shape, model.tensor(spec.name).values});
    }
    edit(tensors);
    nlohmann::json metadata = nlohmann::json::parse(metadata_to_json(model.metadata));
    edit_metadata(metadata);
    return serialise_safetensors({{"lsre", metadata.dump()}}, tensors);
  }

  std::string refusal(std::span<const std::byte> bytes) {
    try {
      model_from_safetensors(parse_safetensors(bytes, "model.safetensors"), "model.safetensors");
    } catch (const ModelFileError& error) {
      return error.what();
    }
    return "(accepted)";
  }

  std::filesystem::path directory_;
};

auto no_change = [](auto&) {};

TEST_F(ModelFileTest, SavedModelLoadsBackIdentical) {
  Model model = small_model();
  model.metadata.name = "round-trip";
  model.metadata.gamma = 0.9F;
  model.metadata.state_band.theta_low = -0.25F;
  model.metadata.state_window = 3;
  model.metadata.warning_band = {0.5F, 0.75F};
  model.metadata.horizontal_fov_deg = {50.0F, 120.0F, 120.0F, 50.0F};
  model.metadata.data_hash = "abc123";
  save_model(path("model.safetensors"), model);
  const Model loaded = load_model(path("model.safetensors"));
  EXPECT_EQ(metadata_to_json(loaded.metadata), metadata_to_json(model.metadata));
  ASSERT_EQ(loaded.tensors.size(), model.tensors.size());
  for (const auto& [name, tensor] : model.tensors) {
    EXPECT_EQ(loaded.tensor(name).shape, tensor.shape) << name;
    EXPECT_EQ(loaded.tensor(name).values, tensor.values) << name;
  }
}

TEST_F(ModelFileTest, AStateClassifierIsKeptAndAVersion2FileHasOne) {
  Model with_state = [] {
    Model small = small_model();
    ModelMetadata metadata = small.metadata;
    metadata.architecture.state_classifier = true;
    return random_model(metadata, 7);
  }();
  EXPECT_EQ(with_state.tensor("state_classifier.layer2.weight").shape, (std::vector<std::int64_t>{1, 6}));
  save_model(path("model.safetensors"), with_state);
  const Model loaded = load_model(path("model.safetensors"));
  EXPECT_TRUE(loaded.metadata.architecture.state_classifier);
  EXPECT_EQ(loaded.tensor("state_classifier.layer1.weight").values,
            with_state.tensor("state_classifier.layer1.weight").values);

  // Version 2 knew one classifier: its files load as such, and say nothing of a state classifier.
  const Model one = small_model();
  const auto as_version_2 = [](nlohmann::json& m) {
    m["version"] = 2;
    m["architecture"].erase("state_classifier");
  };
  const std::vector<std::byte> old_file = bytes_of(one, no_change, as_version_2);
  const Model old_model = model_from_safetensors(parse_safetensors(old_file, "old.safetensors"), "old.safetensors");
  EXPECT_FALSE(old_model.metadata.architecture.state_classifier);
  // A version-2 file holding a state classifier's tensors is refused: version 2 cannot say what they are.
  const auto state_tensors_as_version_2 = [&] {
    std::vector<Float32Tensor> tensors;
    for (const TensorSpec& spec : inference_tensors(with_state.metadata.architecture)) {
      tensors.push_back({spec.name, spec.shape, with_state.tensor(spec.name).values});
    }
    nlohmann::json metadata = nlohmann::json::parse(metadata_to_json(with_state.metadata));
    as_version_2(metadata);
    return serialise_safetensors({{"lsre", metadata.dump()}}, tensors);
  }();
  EXPECT_NE(refusal(state_tensors_as_version_2).find("'state_classifier.layer1."), std::string::npos)
      << refusal(state_tensors_as_version_2);
  EXPECT_NE(refusal(state_tensors_as_version_2).find("is not part of the architecture"), std::string::npos);
  // Version 3 must say whether it has one.
  EXPECT_NE(refusal(bytes_of(one, no_change, [](nlohmann::json& m) { m["architecture"].erase("state_classifier"); }))
                .find("architecture.state_classifier is missing"),
            std::string::npos);
  EXPECT_NE(refusal(bytes_of(one, no_change, [](nlohmann::json& m) { m["architecture"]["state_classifier"] = 1; }))
                .find("architecture.state_classifier must be true or false"),
            std::string::npos);
  // Saying it has one without its tensors names the first missing tensor.
  EXPECT_NE(refusal(bytes_of(one, no_change, [](nlohmann::json& m) { m["architecture"]["state_classifier"] = true; }))
                .find("state_classifier.layer1.weight"),
            std::string::npos);
}

TEST_F(ModelFileTest, TheDefaultArchitectureHasTheDesignSizes) {
  const ModelArchitecture architecture;
  EXPECT_EQ(architecture.conv_output_side(3), 2);  // 64 -> 31 -> 14 -> 6 -> 2
  EXPECT_EQ(architecture.encoder_features(), 4 * 128 * 2 * 2 + 4);
  EXPECT_EQ(architecture.feature_size(), 288);
  const Model model = random_model(ModelMetadata::with_identity_normalisation(architecture), 1);
  EXPECT_EQ(model.tensor("classifier.layer1.weight").shape, (std::vector<std::int64_t>{128, 288}));
  EXPECT_EQ(model.tensor("rssm.gru.weight").shape, (std::vector<std::int64_t>{768, 384}));
}

TEST_F(ModelFileTest, RefusesATruncatedFile) {
  std::vector<std::byte> bytes = bytes_of(small_model(), no_change, no_change);
  bytes.resize(bytes.size() - 10);
  EXPECT_NE(refusal(bytes).find("truncated"), std::string::npos) << refusal(bytes);
  bytes.resize(5);
  EXPECT_NE(refusal(bytes).find("too short"), std::string::npos) << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesAHeaderLengthBeyondTheFile) {
  std::vector<std::byte> bytes = bytes_of(small_model(), no_change, no_change);
  const std::uint64_t huge = bytes.size();
  std::memcpy(bytes.data(), &huge, sizeof(huge));
  EXPECT_NE(refusal(bytes).find("does not fit the file"), std::string::npos) << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesAHeaderThatIsNotJson) {
  std::vector<std::byte> bytes = bytes_of(small_model(), no_change, no_change);
  bytes[8] = std::byte{'#'};
  EXPECT_NE(refusal(bytes).find("header is not valid JSON"), std::string::npos) << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesAMissingTensorNamingIt) {
  const auto bytes = bytes_of(
      small_model(),
      [](std::vector<Float32Tensor>& tensors) {
        std::erase_if(tensors, [](const Float32Tensor& t) { return t.name == "rssm.gru_norm.bias"; });
      },
      no_change);
  EXPECT_NE(refusal(bytes).find("tensor 'rssm.gru_norm.bias' is missing"), std::string::npos) << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesAWrongShapeNamingBothShapes) {
  const Model model = small_model();
  const std::vector<float> values(6 * 9, 0.5F);
  const auto bytes = bytes_of(
      model,
      [&values](std::vector<Float32Tensor>& tensors) {
        for (Float32Tensor& tensor : tensors) {
          if (tensor.name == "classifier.layer1.weight") tensor = {tensor.name, {6, 9}, values};
        }
      },
      no_change);
  const std::string message = refusal(bytes);
  EXPECT_NE(message.find("tensor 'classifier.layer1.weight' has shape [6, 9]"), std::string::npos) << message;
  EXPECT_NE(message.find("needs [6, 12]"), std::string::npos) << message;
}

TEST_F(ModelFileTest, RefusesMetadataThatContradictsTheTensors) {
  const auto bytes = bytes_of(small_model(), no_change, [](nlohmann::json& m) { m["architecture"]["deter"] = 16; });
  const std::string message = refusal(bytes);
  EXPECT_NE(message.find("has shape"), std::string::npos) << message;
  EXPECT_NE(message.find("the architecture in the metadata needs"), std::string::npos) << message;
}

TEST_F(ModelFileTest, RefusesATensorTheArchitectureDoesNotHave) {
  const std::vector<float> values(3, 1.0F);
  const auto bytes = bytes_of(
      small_model(),
      [&values](std::vector<Float32Tensor>& tensors) {
        tensors.push_back({"decoder.extra", {3}, values});
      },
      no_change);
  EXPECT_NE(refusal(bytes).find("tensor 'decoder.extra' is not part of the architecture"), std::string::npos)
      << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesNonFiniteWeights) {
  std::vector<float> values = small_model().tensor("encoder.embed.bias").values;
  values[3] = std::nanf("");
  const auto bytes = bytes_of(
      small_model(),
      [&values](std::vector<Float32Tensor>& tensors) {
        for (Float32Tensor& tensor : tensors) {
          if (tensor.name == "encoder.embed.bias") tensor.values = values;
        }
      },
      no_change);
  EXPECT_NE(refusal(bytes).find("tensor 'encoder.embed.bias' holds NaN at element 3"), std::string::npos)
      << refusal(bytes);
}

TEST_F(ModelFileTest, RefusesAnotherDtypeAndBrokenOffsets) {
  // Hand-made headers: the writer only makes valid F32 files.
  auto file_with = [](const std::string& header, std::size_t data_bytes) {
    std::vector<std::byte> bytes(8 + header.size() + data_bytes);
    const std::uint64_t length = header.size();
    std::memcpy(bytes.data(), &length, 8);
    std::memcpy(bytes.data() + 8, header.data(), header.size());
    return bytes;
  };
  auto parse_error = [](const std::vector<std::byte>& bytes) -> std::string {
    try {
      parse_safetensors(bytes, "x.safetensors");
    } catch (const ModelFileError& error) {
      return error.what();
    }
    return "(accepted)";
  };
  EXPECT_EQ(parse_error(file_with(R"({"a":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})", 4)), "(accepted)")
      << "F16 is valid safetensors; only the model loader refuses it";
  const std::vector<std::tuple<std::string, std::size_t, std::string>> broken = {
      {R"({"a":{"dtype":"Q4","shape":[2],"data_offsets":[0,8]}})", 8, "unknown dtype"},
      {R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,12]}})", 12, "shape and dtype need 8"},
      {R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
       8, "overlaps"},
      {R"({"a":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", 8, "negative"},
      {R"({"__metadata__":{"k":3}})", 0, "__metadata__.k must be a string"},
      {R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
       4, "defines 'a' twice"},
      {std::string(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})") + '\0' + "{\"b\":1}", 4,
       "header holds a NUL byte at offset 62"},
      {"{\"__metadata__\":" + std::string(40, '[') + std::string(40, ']') + "}", 0, "header nests deeper than 32"},
  };
  for (const auto& [header, data_bytes, expected] : broken) {
    const std::string message = parse_error(file_with(header, data_bytes));
    EXPECT_NE(message.find(expected), std::string::npos) << header << " gave: " << message;
  }

  // A valid F16 file is refused by the model loader, naming the dtype.
  const Model model = small_model();
  auto bytes = bytes_of(model, no_change, no_change);
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data(), 8);
  std::string header(reinterpret_cast<const char*>(bytes.data() + 8), length);
  nlohmann::json json = nlohmann::json::parse(header);
  json["encoder.conv1.bias"]["dtype"] = "I32";  // same element size, so the offsets still tile
  const std::string edited = json.dump();
  std::vector<std::byte> data(bytes.begin() + 8 + static_cast<std::ptrdiff_t>(length), bytes.end());
  auto relabelled = file_with(edited, data.size());
  std::memcpy(relabelled.data() + 8 + edited.size(), data.data(), data.size());
  EXPECT_NE(refusal(relabelled).find("tensor 'encoder.conv1.bias' has dtype I32; lsre models are F32"),
            std::string::npos)
      << refusal(relabelled);
}

TEST_F(ModelFileTest, RefusesBadMetadataNamingTheKey) {
  const Model model = small_model();
  auto message_for = [&](auto edit) { return refusal(bytes_of(model, no_change, edit)); };
  EXPECT_NE(message_for([](nlohmann::json& m) { m["rollout"]["gamma"] = 1.5; }).find("rollout.gamma must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["hysteresis"]["state"]["theta_low"] = 0.5;
            }).find("hysteresis.state needs theta_low < theta_high"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["hysteresis"]["warning"]["theta_high"] = -0.5;
            }).find("hysteresis.warning needs theta_low < theta_high"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) { m["rollout"].erase("horizon"); }).find("rollout.horizon is missing"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["hysteresis"]["state"]["window"] = 0;
            }).find("hysteresis.state.window must be in 1..16 ticks, got 0"),
            std::string::npos);
  EXPECT_NE(
      message_for([](nlohmann::json& m) { m["hysteresis"].erase("warning"); }).find("hysteresis.warning is missing"),
      std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["rig"]["horizontal_fov_deg"] = {90, 90, 90};
            }).find("rig.horizontal_fov_deg must have 4 entries"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["rig"]["horizontal_fov_deg"] = {90, 180, 90, 90};
            }).find("rig.horizontal_fov_deg must hold angles in (0, 180) degrees"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["normalisation"]["ego_std"] = {1, 0, 1, 1};
            }).find("normalisation.ego_std must be positive"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["normalisation"]["ego_mean"] = {1, 2};
            }).find("normalisation.ego_mean must have 4 entries"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["architecture"]["image_size"] = 8;
            }).find("architecture is not a valid model"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) { m["version"] = 1; }).find("is 1; this build reads versions 2 and 3"),
            std::string::npos);
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["hysteresis"]["state"]["theta_low"] = -1e39;
            }).find("hysteresis.state.theta_low must be finite as a float32"),
            std::string::npos)
      << "1e39 is a finite double but an infinite float";
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["architecture"]["image_size"] = 4294967312ULL;
            }).find("architecture.image_size is out of range"),
            std::string::npos)
      << "must not wrap to 16";
  EXPECT_NE(message_for([](nlohmann::json& m) { m["architecture"]["deter"] = 1 << 20; }).find("at most"),
            std::string::npos);
  // Each size within its bound, their product far beyond what an int indexes.
  EXPECT_NE(message_for([](nlohmann::json& m) {
              m["architecture"]["image_size"] = 4096;
              m["architecture"]["channels"] = {4096, 4096};
              m["architecture"]["kernel"] = 64;
            }).find("encoder.conv2.weight would hold 68719476736 values, more than 2^30"),
            std::string::npos);
  EXPECT_NE(
      message_for([](nlohmann::json& m) { m["architecture"]["deter"] = 1 << 16; }).find("rssm.gru.weight would hold"),
      std::string::npos);
  const auto no_metadata = serialise_safetensors({}, {});
  EXPECT_NE(refusal(no_metadata).find("not an lsre model file"), std::string::npos);
}

TEST_F(ModelFileTest, NumbersBeyondADoubleAreAModelFileError) {
  // nlohmann reports these as out_of_range, not parse_error.
  const std::string header = R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,1e400]}})";
  std::vector<std::byte> bytes(8 + header.size() + 4);
  const std::uint64_t length = header.size();
  std::memcpy(bytes.data(), &length, 8);
  std::memcpy(bytes.data() + 8, header.data(), header.size());
  EXPECT_THROW(parse_safetensors(bytes, "x.safetensors"), ModelFileError);
  EXPECT_THROW(metadata_from_json(R"({"format": 1e400})"), ModelFileError);
}

TEST_F(ModelFileTest, ADirectoryIsRefusedAsNotAFile) {
  try {
    (void)read_safetensors(directory_.string());
    FAIL() << "a directory was read as a model";
  } catch (const ModelFileError& error) {
    EXPECT_NE(std::string(error.what()).find("not a regular file"), std::string::npos) << error.what();
  }
}

TEST_F(ModelFileTest, SavingNeverLeavesAHalfWrittenFile) {
  save_model(path("model.safetensors"), small_model());
  EXPECT_TRUE(std::filesystem::exists(path("model.safetensors")));
  EXPECT_FALSE(std::filesystem::exists(path("model.safetensors.partial")));
  EXPECT_THROW(load_model(path("absent.safetensors")), ModelFileError);
}

}  // namespace
}  // namespace lsre::models
