// Fast DDS for the daemon's telemetry and commands and for `ace-tool dds`: a participant, and
// typed writers and readers of the project's IDL messages with the two kinds of QoS the design
// asks for. Telemetry is best effort and keep-last, so a slow or absent subscriber never makes a
// write wait; commands are reliable. Topic names are the log's topics without the leading slash
// ("ace/robot/state" for /robot/state), the DDS convention.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

namespace ace::io {

enum class DdsQos {
  kTelemetry,  // best effort, keep last 8, volatile
  kCommand,    // reliable, keep last 32, volatile
};

// One DomainParticipant; writers and readers made from it live no longer than it.
class DdsParticipant {
 public:
  // Throws std::runtime_error naming the domain when Fast DDS refuses to create it.
  DdsParticipant(int domain, const std::string& name);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  // The untyped parts of the typed writers and readers below. `type` is registered once per
  // type name; the participant owns the topics, publishers and subscribers.
  eprosima::fastdds::dds::DataWriter* CreateWriter(const std::string& topic,
                                                   eprosima::fastdds::dds::TopicDataType* type,
                                                   DdsQos qos);
  eprosima::fastdds::dds::DataReader* CreateReader(const std::string& topic,
                                                   eprosima::fastdds::dds::TopicDataType* type,
                                                   DdsQos qos);
  int domain() const { return domain_; }

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
  int domain_;
};

// The DDS topic of a log topic: "/robot/state" -> "ace/robot/state".
std::string DdsTopicName(std::string_view log_topic);

template <class PubSubType>
class DdsWriter {
 public:
  using Message = typename PubSubType::type;
  DdsWriter(DdsParticipant& participant, const std::string& topic, DdsQos qos)
      : writer_(participant.CreateWriter(topic, new PubSubType(), qos)) {}
  // False when Fast DDS refused the sample (never waits with the telemetry QoS).
  bool Write(const Message& message) { return writer_->write(const_cast<Message*>(&message)); }
  // Readers matched so far.
  int matched() const;

 private:
  eprosima::fastdds::dds::DataWriter* writer_;
};

template <class PubSubType>
class DdsReader {
 public:
  using Message = typename PubSubType::type;
  DdsReader(DdsParticipant& participant, const std::string& topic, DdsQos qos)
      : reader_(participant.CreateReader(topic, new PubSubType(), qos)) {}
  // Takes the next sample with valid data; false when none is waiting.
  bool Take(Message& out) {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) return true;
    }
    return false;
  }
  // Blocks up to timeout_s for a sample to be there (non-real-time callers only).
  bool WaitForSample(double timeout_s) {
    return reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(timeout_s));
  }
  // Writers matched so far.
  int matched() const;

 private:
  eprosima::fastdds::dds::DataReader* reader_;
};

template <class PubSubType>
int DdsWriter<PubSubType>::matched() const {
  eprosima::fastdds::dds::PublicationMatchedStatus status;
  writer_->get_publication_matched_status(status);
  return status.current_count;
}

template <class PubSubType>
int DdsReader<PubSubType>::matched() const {
  eprosima::fastdds::dds::SubscriptionMatchedStatus status;
  reader_->get_subscription_matched_status(status);
  return status.current_count;
}

}  // namespace ace::io
