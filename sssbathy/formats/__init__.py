"""File formats sssbathy reads and writes itself (XTF parsing, the npz survey format)."""
