#include "bridge/client_session.hpp"

#include <algorithm>
#include <stdexcept>

namespace flexarm::bridge {

SendBudget::SendBudget(std::size_t max_bytes) : max_bytes_(max_bytes) {
  if (max_bytes == 0) throw std::invalid_argument("send budget: max_bytes 0 (must be > 0)");
}

bool SendBudget::admit(std::size_t buffered_bytes, std::size_t frame_bytes) noexcept {
  const bool fits = buffered_bytes == 0 ||
                    (buffered_bytes <= max_bytes_ && frame_bytes <= max_bytes_ - buffered_bytes);
  if (fits) {
    ++sent_frames_;
    sent_bytes_ += frame_bytes;
  } else {
    ++dropped_frames_;
    dropped_bytes_ += frame_bytes;
  }
  return fits;
}

std::uint64_t SendBudget::takeNewlyDropped() noexcept {
  const std::uint64_t n = dropped_frames_ - reported_dropped_;
  reported_dropped_ = dropped_frames_;
  return n;
}

ClientSession::ClientSession(std::vector<std::uint32_t> channel_ids, std::size_t max_buffered_bytes)
    : budget_(max_buffered_bytes) {
  for (const std::uint32_t id : channel_ids) subscriptions_[id];
}

std::vector<std::string> ClientSession::apply(const ClientMessage& message) {
  std::vector<std::string> errors;
  switch (message.op) {
    case ClientOp::kSubscribe:
      for (const Subscription& s : message.subscriptions) {
        const auto channel = subscriptions_.find(s.channel_id);
        if (channel == subscriptions_.end()) {
          errors.push_back("subscribe: channel " + std::to_string(s.channel_id) +
                           " is not advertised");
        } else if (channel_of_.count(s.id) != 0) {
          errors.push_back("subscribe: subscription id " + std::to_string(s.id) +
                           " is in use (on channel " + std::to_string(channel_of_.at(s.id)) + ")");
        } else if (!channel->second.empty()) {
          errors.push_back("subscribe: channel " + std::to_string(s.channel_id) +
                           " is already subscribed (subscription " +
                           std::to_string(channel->second.front()) + ")");
        } else {
          channel->second.push_back(s.id);
          channel_of_[s.id] = s.channel_id;
        }
      }
      break;
    case ClientOp::kUnsubscribe:
      for (const std::uint32_t id : message.subscription_ids) {
        const auto it = channel_of_.find(id);
        if (it == channel_of_.end()) {
          errors.push_back("unsubscribe: no subscription " + std::to_string(id));
          continue;
        }
        std::vector<std::uint32_t>& ids = subscriptions_.at(it->second);
        ids.erase(std::remove(ids.begin(), ids.end(), id), ids.end());
        channel_of_.erase(it);
      }
      break;
    case ClientOp::kUnsupported:
      errors.push_back("\"" + message.op_name +
                       "\" is not supported: this server is read-only (capabilities: time)");
      break;
  }
  return errors;
}

const std::vector<std::uint32_t>& ClientSession::subscriptionsOf(
    std::uint32_t channel_id) const noexcept {
  static const std::vector<std::uint32_t> kNone;
  const auto it = subscriptions_.find(channel_id);
  return it == subscriptions_.end() ? kNone : it->second;
}

}  // namespace flexarm::bridge
