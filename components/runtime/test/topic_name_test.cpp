#include "alma/runtime/topic_name.hpp"

#include <gtest/gtest.h>

using alma::runtime::ExpandTopicName;
using alma::runtime::TopicNameError;

TEST(TopicName, ValidNames) {
  for (const char* name : {"/alma/joint_state", "/a", "/alma/demo/joint_state", "/x1/y_2"}) {
    EXPECT_EQ(TopicNameError(name), "") << name;
  }
}

TEST(TopicName, InvalidNames) {
  EXPECT_NE(TopicNameError(""), "");
  EXPECT_NE(TopicNameError("/"), "");
  EXPECT_NE(TopicNameError("/alma/"), "");
  EXPECT_NE(TopicNameError("/alma//x"), "");
  EXPECT_NE(TopicNameError("/alma/__x"), "");
  EXPECT_NE(TopicNameError("/alma/1x"), "");
  EXPECT_NE(TopicNameError("/alma/joint-state"), "");
  EXPECT_NE(TopicNameError("/alma joint"), "");
  EXPECT_NE(TopicNameError("alma/x"), "");  // not fully qualified
}

TEST(TopicName, Expansion) {
  EXPECT_EQ(ExpandTopicName("joint_state"), "/joint_state");
  EXPECT_EQ(ExpandTopicName("~/status", "wbc"), "/wbc/status");
  EXPECT_EQ(ExpandTopicName("/alma/x", "wbc"), "/alma/x");
  EXPECT_THROW(ExpandTopicName("~/status"), std::invalid_argument);
  EXPECT_THROW(ExpandTopicName("~status", "wbc"), std::invalid_argument);
  try {
    ExpandTopicName("/alma/joint-state");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("invalid topic name '/alma/joint-state'"), std::string::npos) << e.what();
  }
}
