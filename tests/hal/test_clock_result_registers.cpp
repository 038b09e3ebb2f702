// Clock, Result and register encoding: the small pieces everything else leans on.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "tf/hal/clock.hpp"
#include "tf/hal/register_spec.hpp"
#include "tf/hal/result.hpp"

using namespace tf::hal;

TEST(Clock, ManualClockMovesOnlyForwardAndOnlyWhenTold) {
  ManualClock c(10.0);
  EXPECT_DOUBLE_EQ(c.now_s(), 10.0);
  c.advance(0.25);
  EXPECT_DOUBLE_EQ(c.now_s(), 10.25);
  c.advance(-5.0);  // ignored
  EXPECT_DOUBLE_EQ(c.now_s(), 10.25);
  c.set(9.0);  // earlier: ignored
  EXPECT_DOUBLE_EQ(c.now_s(), 10.25);
  c.set(12.0);
  EXPECT_DOUBLE_EQ(c.now_s(), 12.0);
  // Two threads advancing: no step is lost.
  std::thread a([&] { for (int i = 0; i < 10000; ++i) c.advance(0.001); });
  std::thread b([&] { for (int i = 0; i < 10000; ++i) c.advance(0.001); });
  a.join();
  b.join();
  EXPECT_NEAR(c.now_s(), 32.0, 1e-6);
}

TEST(Clock, SteadyClockStartsNearZeroAndIncreases) {
  SteadyClock c;
  const double t0 = c.now_s();
  EXPECT_GE(t0, 0.0);
  EXPECT_LT(t0, 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GE(c.now_s() - t0, 0.019);
}

TEST(Result, ValueOrError) {
  Result<int> good = 5;
  ASSERT_TRUE(good);
  EXPECT_EQ(*good, 5);
  Result<int> bad = make_error(HalError::Code::kTimeout, "x: timeout");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, HalError::Code::kTimeout);
  EXPECT_EQ(bad.value_or(7), 7);
  Result<void> v;
  EXPECT_TRUE(v);
  Result<void> e = make_error(HalError::Code::kIo, "y");
  EXPECT_FALSE(e);
  EXPECT_EQ(to_string(HalError::Code::kNotFound), "not_found");
}

TEST(RegisterSpec, SignedAndUnsignedEncodingRoundTrips) {
  RegisterSpec t{"sp", RegisterTable::kHoldingRegister, 0, 0.1, true, "degC", RegisterAccess::kReadWrite, "test", false, true};
  EXPECT_DOUBLE_EQ(decode(t, 0x03E8), 100.0);
  EXPECT_DOUBLE_EQ(decode(t, 0xFFFF), -0.1);
  EXPECT_DOUBLE_EQ(decode(t, 0x8000), -3276.8);
  auto raw = encode(t, -12.34);  // rounds to the nearest count
  ASSERT_TRUE(raw);
  EXPECT_EQ(*raw, static_cast<std::uint16_t>(-123));
  EXPECT_FALSE(encode(t, 3276.8));  // one count past the top
  EXPECT_TRUE(encode(t, 3276.7));
  RegisterSpec u{"f", RegisterTable::kHoldingRegister, 0, 0.01, false, "Hz", RegisterAccess::kReadWrite, "test", false, true};
  EXPECT_DOUBLE_EQ(decode(u, 65535), 655.35);
  EXPECT_FALSE(encode(u, -0.01));
  auto nan = encode(u, std::nan(""));
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().code, HalError::Code::kInvalidArgument);
  EXPECT_EQ(register_table_from_string("holding_register"), RegisterTable::kHoldingRegister);
  EXPECT_FALSE(register_table_from_string("holding"));
}
