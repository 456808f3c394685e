#include "relay/canopen/sdo_client.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

#include "relay/canopen/cob_id.hpp"

namespace relay::canopen {

SdoClient::SdoClient(std::uint8_t node_id, SendFrame send, std::chrono::milliseconds timeout,
                     int retries)
    : node_id_(node_id), send_(std::move(send)), timeout_(timeout), retries_(retries) {
  if (!is_valid_node_id(node_id)) {
    throw std::invalid_argument("SdoClient: node id " + std::to_string(node_id) +
                                " is outside 1..127");
  }
  if (timeout.count() <= 0 || retries < 0) {
    throw std::invalid_argument("SdoClient: timeout must be > 0 and retries >= 0");
  }
}

bool SdoClient::start(const SdoTransfer& transfer, SteadyTime now, Completion done,
                      std::string what) {
  if (pending_) return false;
  pending_ = transfer;
  what_ = std::move(what);
  done_ = std::move(done);
  attempts_ = 0;
  send_request(now);
  return true;
}

void SdoClient::cancel() {
  pending_.reset();
  done_ = nullptr;
  deadline_.reset();
}

void SdoClient::send_request(SteadyTime now) {
  const SdoTransfer& transfer = *pending_;
  spdlog::debug("node {}: {} (attempt {})", node_id_, what_, attempts_ + 1);
  if (transfer.kind == SdoTransfer::Kind::kDownload) {
    send_(make_sdo_download(node_id_, transfer.index, transfer.subindex, transfer.value,
                            transfer.size_bytes));
  } else {
    send_(make_sdo_upload_request(node_id_, transfer.index, transfer.subindex));
  }
  if (transfer.supervised) {
    deadline_ = now + timeout_;
  } else {
    deadline_.reset();
  }
}

void SdoClient::complete(const SdoOutcome& outcome) {
  Completion done = std::move(done_);
  cancel();
  if (done) done(outcome);
}

bool SdoClient::handle_response(const SdoResponse& response, SteadyTime) {
  if (!pending_ || response.index != pending_->index || response.subindex != pending_->subindex) {
    return false;
  }
  const bool is_download = pending_->kind == SdoTransfer::Kind::kDownload;
  SdoOutcome outcome;
  outcome.attempts = attempts_ + 1;
  switch (response.kind) {
    case SdoResponse::Kind::kAbort:
      outcome.status = SdoOutcome::Status::kAborted;
      outcome.abort_code = response.abort_code;
      complete(outcome);
      return true;
    case SdoResponse::Kind::kDownloadAck:
      if (!is_download) {
        spdlog::warn("node {}: download acknowledgement for an upload of {:04X}:{:02X}", node_id_,
                     response.index, response.subindex);
        return true;
      }
      complete(outcome);
      return true;
    case SdoResponse::Kind::kUploadExpedited:
      // A download answered with data is not an answer: keep waiting for the acknowledgement.
      if (is_download) return true;
      outcome.value = response.value;
      outcome.size_bytes = response.size_bytes;
      complete(outcome);
      return true;
    case SdoResponse::Kind::kUploadSegmented:
      // The server now waits for segment requests that will not come: release it.
      send_(make_sdo_client_abort(node_id_, response.index, response.subindex,
                                  sdo_abort::kUnknownCommand));
      outcome.status = SdoOutcome::Status::kSegmented;
      complete(outcome);
      return true;
  }
  return true;
}

void SdoClient::tick(SteadyTime now) {
  if (!pending_ || !deadline_ || now < *deadline_) return;
  // Tell the server we gave up on this request before starting a new one (CiA 301).
  send_(make_sdo_client_abort(node_id_, pending_->index, pending_->subindex, sdo_abort::kTimeout));
  if (attempts_ < retries_) {
    ++attempts_;
    spdlog::warn("node {}: no answer to {}, retrying ({}/{})", node_id_, what_, attempts_,
                 retries_);
    send_request(now);
    return;
  }
  SdoOutcome outcome;
  outcome.status = SdoOutcome::Status::kTimedOut;
  outcome.abort_code = sdo_abort::kTimeout;
  outcome.attempts = attempts_ + 1;
  complete(outcome);
}

}  // namespace relay::canopen
