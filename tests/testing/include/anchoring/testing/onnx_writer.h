// Writes tiny ONNX models from test code, so that the OpenCV DNN backend is
// tested on a real network file without downloading one. A minimal protobuf
// encoder of the few ONNX messages needed (onnx.proto3: ModelProto,
// GraphProto, NodeProto, TensorProto, ValueInfoProto, AttributeProto).
#ifndef ANCHORING_TESTING_ONNX_WRITER_H_
#define ANCHORING_TESTING_ONNX_WRITER_H_

#include <filesystem>
#include <string>
#include <vector>

namespace anchoring::testing {

/// A colour classifier: input "data" [1, 3, size, size] -> GlobalAveragePool
/// -> Flatten -> Gemm(weights [classes, 3], bias [classes]) -> Softmax "prob".
/// The class logits are therefore weights * mean channel values + bias.
/// Without `softmax` the output "prob" holds the raw logits.
/// Returns the serialized ModelProto (ir_version 7, opset 11).
std::string MeanColourClassifierOnnx(int size, const std::vector<float>& weights, const std::vector<float>& bias,
                                     bool softmax = true);

/// Writes `bytes` to `path`; throws std::runtime_error when it cannot.
void WriteFile(const std::filesystem::path& path, const std::string& bytes);

}  // namespace anchoring::testing

#endif  // ANCHORING_TESTING_ONNX_WRITER_H_
