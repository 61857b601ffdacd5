#pragma once
// The Fast DDS participant QoS of the tests' independent Fast DDS subscribers
// (fastdds_attitude_subscriber, ros2/fastdds_imu_subscriber): 127.0.0.1 only, so they meet
// Cyclone DDS configured by config/cyclonedds-loopback.xml and send nothing off the host.
// No builtin transports (no shared memory, no default UDP), UDPv4 whitelisted to 127.0.0.1,
// initial peer 127.0.0.1, and unicast discovery on 127.0.0.1: with its own unicast locators
// (port 0: the domain's well-known ports) Fast DDS adds no multicast locator and joins no
// group.

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <memory>
#include <string>

namespace startrack::test {

inline eprosima::fastdds::dds::DomainParticipantQos fastdds_loopback_qos(const std::string& name) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  qos.name(name);
  qos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  qos.transport().user_transports.push_back(udp);
  eprosima::fastrtps::rtps::Locator_t loopback;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(loopback, "127.0.0.1");
  qos.wire_protocol().builtin.initialPeersList.push_back(loopback);
  qos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(loopback);
  qos.wire_protocol().default_unicast_locator_list.push_back(loopback);
  return qos;
}

}  // namespace startrack::test
