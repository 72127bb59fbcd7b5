// One source of truth for config ranges: every value the schema accepts is either accepted by
// the world, the tasks and the agents, or refused at config time by a check that names where the
// value came from. Each numeric key is tried at both ends of its schema range.

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "farm/experiment.hpp"

namespace headstart::farm {
namespace {

std::shared_ptr<const io::Config> Base() {
  io::Config c = io::DefaultConfig(ExperimentSchema());
  for (const char* task : {"scripted", "head", "dribble"})
    c = c.With(std::string(task) + ".enabled", "true", "test");
  return std::make_shared<const io::Config>(c.With("head.wundt_calibrate", "true", "test"));
}

std::string Number(double value) {
  std::ostringstream text;
  text.precision(17);
  text << value;
  return text.str();
}

TEST(ConfigRanges, EveryValueTheSchemaAcceptsIsAcceptedOrRefusedAtConfigTimeNamingItsOrigin) {
  const auto base = Base();
  ASSERT_NO_THROW(BuildExperiment(base));
  int tried = 0;
  for (const io::KeySpec& key : ExperimentSchema().keys()) {
    if (key.type != io::KeyType::kInt && key.type != io::KeyType::kDouble) continue;
    for (const auto& bound : {key.min, key.max}) {
      if (!bound) continue;
      const std::string value = Number(*bound);
      const auto config = std::make_shared<const io::Config>(base->With(key.name, value, "--set"));
      ++tried;
      try {
        BuildExperiment(config);
      } catch (const InputError& error) {
        const std::string text = error.what();
        EXPECT_NE(text.find("--set"), std::string::npos)
            << key.name << " = " << value
            << " is refused without naming where it came from: " << text;
      } catch (const std::exception& error) {
        ADD_FAILURE() << key.name << " = " << value << ": " << error.what();
      }
    }
  }
  EXPECT_GT(tried, 100);
}

TEST(ConfigRanges, CrossKeyConstraintsOfTheFieldNameTheirOrigin) {
  const auto base = Base();
  const auto refused = [&](const std::string& key, const std::string& value,
                           const std::string& words) {
    try {
      BuildExperiment(std::make_shared<const io::Config>(base->With(key, value, "--set")));
    } catch (const InputError& error) {
      const std::string text = error.what();
      EXPECT_EQ(text.rfind("--set: " + key, 0), 0u) << text;
      EXPECT_NE(text.find(words), std::string::npos) << text;
      return;
    }
    ADD_FAILURE() << key << " = " << value << " was accepted";
  };
  refused("field.border", "0.2", "must exceed field.goal_depth");
  refused("field.goal_depth", "0.1", "must exceed field.post_diameter");
  refused("field.goal_width", "3.95", "does not fit");
  // The message starts at the key that was set, not at the one left at its default.
  try {
    BuildExperiment(
        std::make_shared<const io::Config>(base->With("field.goal_depth", "0.75", "a.ini:3")));
    ADD_FAILURE() << "field.goal_depth = 0.75 was accepted";
  } catch (const InputError& error) {
    const std::string text = error.what();
    EXPECT_EQ(text.rfind("a.ini:3: field.border = 0.7 (default) must exceed", 0), 0u) << text;
  }
  // The damping the world used to refuse above 1 is now bounded by the schema alone.
  EXPECT_NO_THROW(BuildExperiment(
      std::make_shared<const io::Config>(base->With("physics.ball_linear_damping", "1", "--set"))));
  EXPECT_THROW(base->With("physics.ball_linear_damping", "2", "--set"), InputError);
}

}  // namespace
}  // namespace headstart::farm
