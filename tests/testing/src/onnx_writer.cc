#include "anchoring/testing/onnx_writer.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace anchoring::testing {

namespace {

// Protobuf wire format: a key is (field << 3) | wire type; 0 varint, 2 length-delimited, 5 fixed32.
void Varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}
void Key(std::string& out, int field, int wire) { Varint(out, (static_cast<std::uint64_t>(field) << 3) | wire); }
void Int(std::string& out, int field, std::int64_t v) {
  Key(out, field, 0);
  Varint(out, static_cast<std::uint64_t>(v));
}
void Bytes(std::string& out, int field, const std::string& bytes) {
  Key(out, field, 2);
  Varint(out, bytes.size());
  out += bytes;
}
void Float(std::string& out, int field, float f) {
  Key(out, field, 5);
  char buf[4];
  std::memcpy(buf, &f, 4);  // little-endian on every machine we build for
  out.append(buf, 4);
}

std::string Tensor(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<float>& data) {
  std::string t;
  for (std::int64_t d : dims) Int(t, 1, d);  // dims
  Int(t, 2, 1);                               // data_type FLOAT
  Bytes(t, 8, name);                          // name
  Bytes(t, 9, std::string(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float)));  // raw_data
  return t;
}

std::string ValueInfo(const std::string& name, const std::vector<std::int64_t>& dims) {
  std::string shape;
  for (std::int64_t d : dims) {
    std::string dim;
    Int(dim, 1, d);  // dim_value
    Bytes(shape, 1, dim);
  }
  std::string tensor_type;
  Int(tensor_type, 1, 1);  // elem_type FLOAT
  Bytes(tensor_type, 2, shape);
  std::string type;
  Bytes(type, 1, tensor_type);
  std::string info;
  Bytes(info, 1, name);
  Bytes(info, 2, type);
  return info;
}

std::string IntAttribute(const std::string& name, std::int64_t v) {
  std::string a;
  Bytes(a, 1, name);
  Int(a, 3, v);   // i
  Int(a, 20, 2);  // type INT
  return a;
}

std::string FloatAttribute(const std::string& name, float v) {
  std::string a;
  Bytes(a, 1, name);
  Float(a, 2, v);  // f
  Int(a, 20, 1);   // type FLOAT
  return a;
}

std::string Node(const std::string& op, const std::vector<std::string>& inputs, const std::string& output,
                 const std::vector<std::string>& attributes = {}) {
  std::string n;
  for (const std::string& i : inputs) Bytes(n, 1, i);
  Bytes(n, 2, output);
  Bytes(n, 3, op + "_" + output);
  Bytes(n, 4, op);
  for (const std::string& a : attributes) Bytes(n, 5, a);
  return n;
}

}  // namespace

std::string MeanColourClassifierOnnx(int size, const std::vector<float>& weights, const std::vector<float>& bias,
                                     bool softmax) {
  const auto classes = static_cast<std::int64_t>(bias.size());
  if (weights.size() != bias.size() * 3) throw std::invalid_argument("weights must be classes x 3");
  std::string graph;
  Bytes(graph, 1, Node("GlobalAveragePool", {"data"}, "pooled"));
  Bytes(graph, 1, Node("Flatten", {"pooled"}, "flat", {IntAttribute("axis", 1)}));
  Bytes(graph, 1, Node("Gemm", {"flat", "weights", "bias"}, "logits",
                       {FloatAttribute("alpha", 1.0f), FloatAttribute("beta", 1.0f), IntAttribute("transB", 1)}));
  if (softmax) {
    Bytes(graph, 1, Node("Softmax", {"logits"}, "prob", {IntAttribute("axis", 1)}));
  } else {
    Bytes(graph, 1, Node("Identity", {"logits"}, "prob"));
  }
  Bytes(graph, 2, "mean_colour_classifier");
  Bytes(graph, 5, Tensor("weights", {classes, 3}, weights));
  Bytes(graph, 5, Tensor("bias", {classes}, bias));
  Bytes(graph, 11, ValueInfo("data", {1, 3, size, size}));
  Bytes(graph, 12, ValueInfo("prob", {1, classes}));
  std::string opset;
  Bytes(opset, 1, "");
  Int(opset, 2, 11);
  std::string model;
  Int(model, 1, 7);  // ir_version
  Bytes(model, 2, "anchord-tests");
  Bytes(model, 7, graph);
  Bytes(model, 8, opset);
  return model;
}

void WriteFile(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace anchoring::testing
