// SHA-256 (OpenSSL's EVP interface) of bytes and of files, as lowercase hex.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>

namespace needle {
std::string sha256Hex(std::string_view bytes);
std::string sha256OfFile(const std::filesystem::path& file);  // InputError if unreadable
}  // namespace needle
