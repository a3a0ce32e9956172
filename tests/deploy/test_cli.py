"""``petriflow deploy`` and ``petriflow replay`` on the command line."""

from __future__ import annotations

from collections import deque
from pathlib import Path

from petriflow.cli import main
from petriflow.deploy import partition
from petriflow.deploy._part import Share
from petriflow.graph import load_graph_file
from petriflow.runtime import save_record

HERE = Path(__file__).resolve().parent
CHAIN = str(HERE / "chain_graph.py")


def test_the_template_and_the_dataflow(tmp_path, capsys):
    assert main(["deploy", CHAIN, "--parts-template"]) == 0
    template = capsys.readouterr().out
    (tmp_path / "parts.toml").write_text(template)
    out = tmp_path / "df.yml"
    assert main(["deploy", CHAIN, "--parts", str(tmp_path / "parts.toml"), "-o", str(out),
                 "--steps", "100", "--env", "A=b"]) == 0
    text = out.read_text()
    assert "4 parts" in capsys.readouterr().out
    assert text.count("  - id: ") == 4 and 'A: "b"' in text and "--steps 100" in text


def test_a_bad_map_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "parts.toml").write_text('a = ["source"]\n')
    assert main(["deploy", CHAIN, "--parts", str(tmp_path / "parts.toml"), "-o",
                 str(tmp_path / "df.yml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("petriflow deploy: error: graph 'chain': node 'double' is in no part")
    assert not (tmp_path / "df.yml").exists()


def test_replay_joins_the_parts_records(tmp_path, capsys):
    graph = load_graph_file(CHAIN).graph()
    parts = {"front": ["source", "double"], "back": ["as_array", "sink"]}
    split = partition(graph, parts)
    wires: deque = deque()
    shares = {p: Share(graph, split, p, lambda link, i, v: wires.append((link, i, v)))
              for p in parts}
    for _ in range(30):
        for share in shares.values():
            share.rt.run(steps=5)
            while wires:
                link, i, value = wires.popleft()
                shares[link.target].receive(link.id, i, value)
    paths = []
    for p, share in shares.items():
        save_record(share.rt.record, tmp_path / f"{p}.json")
        paths.append(str(tmp_path / f"{p}.json"))
    assert main(["replay", CHAIN, *paths, "-o", str(tmp_path / "joined.json")]) == 0
    assert "2 parts' records joined" in capsys.readouterr().out
    # the joined record is a record of the one net, and replays alone
    assert main(["replay", CHAIN, str(tmp_path / "joined.json")]) == 0
