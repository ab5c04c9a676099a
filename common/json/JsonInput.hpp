// Reading JSON inputs with errors that say `file: /json/path: what was expected`.
// Every object a reader visits declares its allowed keys, so unknown keys are errors.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "common/errors/InputError.hpp"

namespace needle {

class JsonInput {
 public:
  JsonInput(const nlohmann::json& value, std::string file, std::string path);

  // Parses a file; a missing or unreadable file or a syntax error is an InputError.
  static nlohmann::json parseFile(const std::filesystem::path& file);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_.empty() ? root_path_ : path_; }
  const nlohmann::json& raw() const { return *value_; }

  [[noreturn]] void fail(const std::string& what) const;

  // Objects.
  void allowOnly(std::initializer_list<const char*> keys) const;
  bool has(const std::string& key) const;
  JsonInput at(const std::string& key) const;                  // required member
  std::optional<JsonInput> find(const std::string& key) const;  // optional member

  // Arrays.
  std::size_t size() const;
  JsonInput at(std::size_t index) const;

  // Scalars.
  bool isString() const { return value_->is_string(); }
  bool isNumber() const { return value_->is_number(); }
  bool isArray() const { return value_->is_array(); }
  bool isObject() const { return value_->is_object(); }
  double number() const;
  double positive() const;     // > 0
  double nonNegative() const;  // >= 0
  long integer() const;
  long integerAtLeast(long min) const;
  bool boolean() const;
  std::string string() const;
  std::string oneOf(std::initializer_list<const char*> choices) const;
  std::vector<double> numbers() const;  // array of numbers
  std::vector<std::vector<double>> matrix() const;  // array of equal-length arrays

  // Convenience for members with defaults.
  double number(const std::string& key, double fallback) const;
  double positive(const std::string& key, double fallback) const;
  std::string string(const std::string& key, const std::string& fallback) const;

 private:
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
  static inline const std::string root_path_ = "/";
};

}  // namespace needle
