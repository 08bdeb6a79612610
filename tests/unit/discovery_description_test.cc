// describeDiscovery: what a service says about how it finds the others when it finds nobody.
#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fastdds/dds/core/policy/QosPolicies.hpp>

#include "services/dds/dds_node.h"

namespace quad::services {
namespace {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

Locator_t udp(const char* address, uint32_t port) {
  Locator_t l;
  IPLocator::setIPv4(l, address);
  l.port = port;
  return l;
}

TEST(DescribeDiscovery, TheDefaultIsMulticastOnTheDomainsPort) {
  const eprosima::fastdds::dds::WireProtocolConfigQos wire;
  EXPECT_EQ(describeDiscovery(wire, 0),
            "simple discovery, multicast 239.255.0.1:7400 (Fast DDS default), initial peers: the "
            "multicast group (Fast DDS default)");
  EXPECT_THAT(describeDiscovery(wire, 232), ::testing::HasSubstr("239.255.0.1:65400"));
}

TEST(DescribeDiscovery, UnicastLocatorsAloneTurnMulticastOffAndThePeersAreListed) {
  eprosima::fastdds::dds::WireProtocolConfigQos wire;
  wire.builtin.metatrafficUnicastLocatorList.push_back(udp("10.0.0.1", 7410));
  wire.builtin.initialPeersList.push_back(udp("10.0.0.2", 7410));
  wire.builtin.initialPeersList.push_back(udp("10.0.0.3", 7412));
  const std::string d = describeDiscovery(wire, 0);
  EXPECT_THAT(d,
              ::testing::HasSubstr("multicast off, metatraffic unicast [UDPv4:[10.0.0.1]:7410]"));
  EXPECT_THAT(d,
              ::testing::HasSubstr("initial peers [UDPv4:[10.0.0.2]:7410, UDPv4:[10.0.0.3]:7412]"));
  wire.builtin.initialPeersList.clear();
  EXPECT_THAT(describeDiscovery(wire, 0), ::testing::EndsWith(", no initial peers"));
}

TEST(DescribeDiscovery, AnExplicitMulticastGroupAndADiscoveryServerAreNamed) {
  eprosima::fastdds::dds::WireProtocolConfigQos wire;
  wire.builtin.metatrafficMulticastLocatorList.push_back(udp("239.255.0.9", 7900));
  EXPECT_THAT(describeDiscovery(wire, 0),
              ::testing::HasSubstr("multicast [UDPv4:[239.255.0.9]:7900], initial peers: the "
                                   "multicast group"));
  wire.builtin.discovery_config.discoveryProtocol =
      eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  eprosima::fastdds::rtps::RemoteServerAttributes server;
  server.metatrafficUnicastLocatorList.push_back(udp("10.0.0.9", 11811));
  wire.builtin.discovery_config.m_DiscoveryServers.push_back(server);
  EXPECT_THAT(describeDiscovery(wire, 0),
              ::testing::StartsWith("discovery server client of [UDPv4:[10.0.0.9]:11811]"));
}

}  // namespace
}  // namespace quad::services
