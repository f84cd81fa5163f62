"""Write a tiny llama-architecture GGUF with random weights and a byte-fallback SentencePiece-style
vocab (pip install gguf==0.19.0, which brings numpy). Nothing downloaded: every weight and token
is generated here, from numpy.random.default_rng(SEED). About 0.5 MB, written in about a second;
llama.cpp serves it at thousands of tokens/s and its output is deterministic garbage (a GBNF
`grammar` request field can force that garbage into well-formed XML).

Usage: make_random_gguf.py OUT.gguf [SEED]
(After the team's shared/tools/make_random_gguf.py, which CI cannot see; context raised from 2048 to 8192
tokens because the byte-level vocab turns the Appendix C prompts into ~2,000+ tokens.)
"""
import sys

import numpy as np
from gguf import GGUFWriter, LlamaFileType, TokenType

out = sys.argv[1] if len(sys.argv) > 1 else "random-tiny-llama.gguf"
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
rng = np.random.default_rng(seed)
n_embd, n_layer, n_head, n_head_kv, n_ff, n_ctx = 64, 2, 4, 2, 128, 8192
head_dim = n_embd // n_head

# Vocab: 3 specials, 256 byte-fallback tokens, printable ASCII pieces, a few MJCF-ish pieces.
toks = ["<unk>", "<s>", "</s>"]
types = [TokenType.UNKNOWN, TokenType.CONTROL, TokenType.CONTROL]
toks += [f"<0x{b:02X}>" for b in range(256)]
types += [TokenType.BYTE] * 256
words = ["<mujoco", "<body", "<joint", "<geom", "name=", "range=", "/>", "</body>", "</mujoco>", "the", "a"]
pieces = ["\u2581"] + [chr(c) for c in range(33, 127)] + ["\u2581" + w for w in words]
toks += pieces
types += [TokenType.NORMAL] * len(pieces)
scores = [0.0] * 259 + [-float(i) for i in range(len(pieces))]

w = GGUFWriter(out, "llama")
w.add_name("random-tiny-llama")
w.add_context_length(n_ctx)
w.add_embedding_length(n_embd)
w.add_block_count(n_layer)
w.add_feed_forward_length(n_ff)
w.add_head_count(n_head)
w.add_head_count_kv(n_head_kv)
w.add_layer_norm_rms_eps(1e-5)
w.add_rope_dimension_count(head_dim)
w.add_rope_freq_base(10000.0)
w.add_vocab_size(len(toks))
w.add_file_type(LlamaFileType.ALL_F32)
w.add_tokenizer_model("llama")
w.add_tokenizer_pre("default")
w.add_token_list(toks)
w.add_token_scores(scores)
w.add_token_types(types)
w.add_bos_token_id(1)
w.add_eos_token_id(2)
w.add_unk_token_id(0)
w.add_add_bos_token(True)
w.add_add_eos_token(False)
w.add_chat_template(
    "{% for m in messages %}<|{{ m['role'] }}|>{{ m['content'] }}\n{% endfor %}"
    "{% if add_generation_prompt %}<|assistant|>{% endif %}"
)


def tensor(name, *shape, scale=0.02):
    w.add_tensor(name, (rng.standard_normal(shape) * scale).astype(np.float32))


tensor("token_embd.weight", len(toks), n_embd, scale=1.0)
for i in range(n_layer):
    w.add_tensor(f"blk.{i}.attn_norm.weight", np.ones(n_embd, np.float32))
    tensor(f"blk.{i}.attn_q.weight", n_embd, n_embd)
    tensor(f"blk.{i}.attn_k.weight", n_head_kv * head_dim, n_embd)
    tensor(f"blk.{i}.attn_v.weight", n_head_kv * head_dim, n_embd)
    tensor(f"blk.{i}.attn_output.weight", n_embd, n_embd)
    w.add_tensor(f"blk.{i}.ffn_norm.weight", np.ones(n_embd, np.float32))
    tensor(f"blk.{i}.ffn_gate.weight", n_ff, n_embd)
    tensor(f"blk.{i}.ffn_up.weight", n_ff, n_embd)
    tensor(f"blk.{i}.ffn_down.weight", n_embd, n_ff)
w.add_tensor("output_norm.weight", np.ones(n_embd, np.float32))
tensor("output.weight", len(toks), n_embd, scale=1.0)
w.write_header_to_file()
w.write_kv_data_to_file()
w.write_tensors_to_file()
w.close()
print("wrote", out, "n_vocab", len(toks))
