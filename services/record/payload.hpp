#pragma once
/// A recorded sample's bytes to and from its IDL type: the CDR encoding Fast DDS's type support
/// writes (docs/recording.md), used by exo_record, exo_replay and exo_learner --train-from.
/// Not real-time safe (encode allocates).

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <vector>

namespace exo::record {

/// Decodes `bytes` as PubSub's type into `out`; false when they do not decode.
template <typename PubSub>
bool decode_payload(PubSub& type, std::vector<std::uint8_t>& bytes, typename PubSub::type& out) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload;
  payload.data = bytes.data();  // borrowed: released below, before the payload frees it
  payload.length = static_cast<std::uint32_t>(bytes.size());
  payload.max_size = payload.length;
  const bool ok = type.deserialize(&payload, &out);
  payload.data = nullptr;
  return ok;
}

/// Encodes `sample` (a copy: serialize() takes a non-const pointer) into `bytes`; false when it
/// does not serialise.
template <typename PubSub>
bool encode_payload(PubSub& type, typename PubSub::type sample, std::vector<std::uint8_t>& bytes) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) return false;
  bytes.assign(payload.data, payload.data + payload.length);
  return true;
}

}  // namespace exo::record
