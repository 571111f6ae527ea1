// The client allow-list: addresses, CIDR blocks, IPv4-mapped IPv6 peers, bad entries.
#include <gtest/gtest.h>

#include "daemon/servers/net.h"

namespace pv {
namespace {

bool allows(const std::vector<std::string>& entries, const std::string& peer) {
  auto list = AllowList::parse(entries);
  EXPECT_TRUE(list) << list.error().describe();
  return list && list->allows(peer);
}

TEST(AllowList, EmptyAllowsEveryone) {
  EXPECT_TRUE(allows({}, "203.0.113.9"));
  EXPECT_TRUE(allows({}, "2001:db8::1"));
}

TEST(AllowList, Ipv4AddressesAndBlocks) {
  EXPECT_TRUE(allows({"192.168.10.11"}, "192.168.10.11"));
  EXPECT_FALSE(allows({"192.168.10.11"}, "192.168.10.12"));
  EXPECT_TRUE(allows({"192.168.10.0/24"}, "192.168.10.255"));
  EXPECT_FALSE(allows({"192.168.10.0/24"}, "192.168.11.0"));
  EXPECT_TRUE(allows({"10.0.0.128/25"}, "10.0.0.200"));
  EXPECT_FALSE(allows({"10.0.0.128/25"}, "10.0.0.127"));
  EXPECT_TRUE(allows({"0.0.0.0/0"}, "8.8.8.8"));
  EXPECT_FALSE(allows({"0.0.0.0/0"}, "::1"));
}

TEST(AllowList, Ipv6AndMappedPeers) {
  EXPECT_TRUE(allows({"fd00:1:2:3::/64"}, "fd00:1:2:3:aaaa::1"));
  EXPECT_FALSE(allows({"fd00:1:2:3::/64"}, "fd00:1:2:4::1"));
  EXPECT_TRUE(allows({"::1"}, "::1"));
  // A dual-stack listener sees IPv4 clients as ::ffff:a.b.c.d: they match IPv4 entries.
  EXPECT_TRUE(allows({"127.0.0.0/8"}, "::ffff:127.0.0.1"));
  EXPECT_TRUE(allows({"::ffff:192.168.1.5"}, "192.168.1.5"));
  EXPECT_FALSE(allows({"127.0.0.0/8"}, "::2"));
}

TEST(AllowList, BadEntriesNameTheEntry) {
  for (const char* bad : {"localhost", "192.168.1.0/33", "::/129", "10.0.0.0/", "10.0.0.0/x", "1.2.3"}) {
    auto list = AllowList::parse({"127.0.0.1", bad});
    ASSERT_FALSE(list) << bad;
    EXPECT_EQ(list.error().code, Errc::kConfig);
    EXPECT_NE(list.error().message.find(bad), std::string::npos) << list.error().message;
  }
  auto list = AllowList::parse({"10.0.0.0/8"});
  ASSERT_TRUE(list);
  EXPECT_FALSE(list->allows(std::string("not an address")));
}

}  // namespace
}  // namespace pv
