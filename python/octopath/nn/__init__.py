"""The networks (PyTorch): OctoPath's encoder-decoder, and its training and ONNX export."""
