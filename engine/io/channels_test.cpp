// Channel names (docs/conventions.md): base channels and units, including the derived names
// of decomposed parts and load parts. Exact string results, no tolerances.
#include <gtest/gtest.h>

#include "engine/io/channels.hpp"

namespace bio = basintwin::io;

TEST(ChannelBase, StripsPartThenLoadPartSuffix) {
  EXPECT_EQ(bio::channel_base("surge"), "surge");
  EXPECT_EQ(bio::channel_base("surge.odd"), "surge");
  EXPECT_EQ(bio::channel_base("surge.even_sub"), "surge");
  EXPECT_EQ(bio::channel_base("surge.even_super"), "surge");
  EXPECT_EQ(bio::channel_base("eta.WG9.h3"), "eta.WG9");
  EXPECT_EQ(bio::channel_base("force.Fx.drag"), "force.Fx");
  EXPECT_EQ(bio::channel_base("force.Fz.added_mass.even"), "force.Fz");
  // A name that is only a suffix, or has it inside, is left alone.
  EXPECT_EQ(bio::channel_base(".odd"), ".odd");
  EXPECT_EQ(bio::channel_base("odd"), "odd");
  EXPECT_EQ(bio::channel_base("my.odd.gauge"), "my.odd.gauge");
}

TEST(ChannelUnit, DesignSectionTwoNames) {
  for (const char* m : {"eta.WG1", "eta.WG11", "paddle.stroke", "surge", "sway", "heave"}) {
    EXPECT_EQ(bio::channel_unit(m), "m") << m;
  }
  for (const char* deg : {"roll", "pitch", "yaw.even_sub"})
    EXPECT_EQ(bio::channel_unit(deg), "deg") << deg;
  for (const char* n : {"tension.ML1", "force.Fx", "force.Fy.odd", "force.Fz.drag", "mooring.Fx"}) {
    EXPECT_EQ(bio::channel_unit(n), "N") << n;
  }
  for (const char* nm : {"force.Mx", "force.My.inertia.even", "mooring.Mz"}) {
    EXPECT_EQ(bio::channel_unit(nm), "N m") << nm;
  }
}

TEST(ChannelUnit, UnknownNamesHaveNoUnit) {
  for (const char* other : {"", "time", "surgeX", "force.Fw", "probe3", "eta", "Surge"}) {
    EXPECT_EQ(bio::channel_unit(other), "") << other;
  }
}
