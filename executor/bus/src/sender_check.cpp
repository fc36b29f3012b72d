#include "sender_check.hpp"

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

namespace parex::bus {

GuidHead guid_head_of(const std::string& name) {
  std::unique_ptr<X509_NAME, decltype(&X509_NAME_free)> subject(X509_NAME_new(), &X509_NAME_free);
  auto add = [&](const char* field, const std::string& value) {
    X509_NAME_add_entry_by_txt(subject.get(), field, MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0);
  };
  add("O", "parex");  // the order of `openssl req -subj /O=parex/CN=NAME`
  add("CN", name);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  GuidHead head{};
  if (!X509_NAME_digest(subject.get(), EVP_sha256(), md, &length) || length < 6) return head;
  // The first bit set, then the digest's first 47 bits.
  head[0] = static_cast<std::uint8_t>(0x80 | (md[0] >> 1));
  for (int i = 1; i < 6; ++i) head[i] = static_cast<std::uint8_t>((md[i - 1] << 7) | (md[i] >> 1));
  return head;
}

namespace {
void openssl_free(char* p) { OPENSSL_free(p); }

std::unique_ptr<X509, decltype(&X509_free)> read_certificate(const std::string& file) {
  const std::string path = file.rfind("file://", 0) == 0 ? file.substr(7) : file;
  std::unique_ptr<X509, decltype(&X509_free)> none(nullptr, &X509_free);
  std::unique_ptr<FILE, decltype(&std::fclose)> in(std::fopen(path.c_str(), "r"), &std::fclose);
  if (!in) return none;
  return {PEM_read_X509(in.get(), nullptr, nullptr, nullptr), &X509_free};
}

std::string asn1_time(const ASN1_TIME* t) {
  std::unique_ptr<BIO, decltype(&BIO_free)> out(BIO_new(BIO_s_mem()), &BIO_free);
  ASN1_TIME_print(out.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

}  // namespace

std::string certificate_problem(const std::string& file) {
  const auto cert = read_certificate(file);
  if (!cert) return {};
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0) return "expired on " + asn1_time(X509_get0_notAfter(cert.get()));
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0) return "not valid before " + asn1_time(X509_get0_notBefore(cert.get()));
  return {};
}

std::string certificate_subject(const std::string& file) {
  const auto cert = read_certificate(file);
  if (!cert) return {};
  std::unique_ptr<char, decltype(&openssl_free)> line(X509_NAME_oneline(X509_get_subject_name(cert.get()), nullptr, 0), &openssl_free);
  return line ? std::string(line.get()) : std::string();
}

bool SenderCheck::allows(const char* topic, const std::string& agent, const GuidHead& sender) {
  if (agent.empty()) return true;
  std::lock_guard lock(mutex_);
  auto [it, inserted] = verdicts_.try_emplace({agent, sender}, false);
  if (!inserted) return it->second;
  for (std::string name = agent;;) {
    if (guid_head_of(name) == sender) {
      it->second = true;
      return true;
    }
    const auto dot = name.rfind('.');
    if (dot == std::string::npos || dot == 0) break;
    name.resize(dot);
  }
  char hex[13];
  std::snprintf(hex, sizeof hex, "%02x%02x%02x%02x%02x%02x", sender[0], sender[1], sender[2], sender[3], sender[4], sender[5]);
  spdlog::warn("DDS Security: dropped {} samples naming agent {} from participant {}...: its certificate is not {}'s (CN={},O=parex)", topic, agent,
               hex, agent, agent);
  return false;
}

}  // namespace parex::bus
