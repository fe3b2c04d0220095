#include "ace/io/dds.hpp"

#include <map>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

namespace ace::io {

namespace dds = eprosima::fastdds::dds;

class DdsParticipant::Impl {
 public:
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::map<std::string, dds::Topic*> topics;

  dds::Topic* TopicFor(const std::string& name, dds::TopicDataType* type) {
    dds::TypeSupport support(type);
    const std::string type_name = support.get_type_name();
    if (participant->find_type(type_name).empty()) {
      if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error("DDS: could not register type " + type_name);
      }
    }
    auto found = topics.find(name);
    if (found != topics.end()) return found->second;
    dds::Topic* topic = participant->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw std::runtime_error("DDS: could not create topic " + name);
    topics[name] = topic;
    return topic;
  }
};

namespace {

template <class Qos>
void Apply(Qos& q, DdsQos qos) {
  if (qos == DdsQos::kTelemetry) {
    q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 8;
  } else {
    q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 32;
  }
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
}

}  // namespace

DdsParticipant::DdsParticipant(int domain, const std::string& name)
    : impl_(std::make_unique<Impl>()), domain_(domain) {
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  qos.name(name);
  impl_->participant = dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(domain), qos);
  if (impl_->participant == nullptr) {
    throw std::runtime_error("DDS: could not create a participant in domain " +
                             std::to_string(domain));
  }
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    throw std::runtime_error("DDS: could not create a publisher and subscriber in domain " +
                             std::to_string(domain));
  }
}

DdsParticipant::~DdsParticipant() {
  if (impl_->participant != nullptr) {
    impl_->participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  }
}

dds::DataWriter* DdsParticipant::CreateWriter(const std::string& topic, dds::TopicDataType* type,
                                              DdsQos qos) {
  dds::Topic* t = impl_->TopicFor(topic, type);
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  Apply(q, qos);
  dds::DataWriter* writer = impl_->publisher->create_datawriter(t, q);
  if (writer == nullptr) throw std::runtime_error("DDS: could not create a writer on " + topic);
  return writer;
}

dds::DataReader* DdsParticipant::CreateReader(const std::string& topic, dds::TopicDataType* type,
                                              DdsQos qos) {
  dds::Topic* t = impl_->TopicFor(topic, type);
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  Apply(q, qos);
  dds::DataReader* reader = impl_->subscriber->create_datareader(t, q);
  if (reader == nullptr) throw std::runtime_error("DDS: could not create a reader on " + topic);
  return reader;
}

std::string DdsTopicName(std::string_view log_topic) {
  if (!log_topic.empty() && log_topic.front() == '/') log_topic.remove_prefix(1);
  return "ace/" + std::string(log_topic);
}

}  // namespace ace::io
