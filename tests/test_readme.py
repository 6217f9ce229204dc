"""The README's hand-composed pipeline (env, module, loss, collector, buffer) runs as written."""

import re
from pathlib import Path

import torch

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_example() -> str:
    text = README.read_text()
    section = text.split("## Compose a pipeline by hand", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_example_trains_and_reports(capsys) -> None:
    namespace: dict = {}
    torch.manual_seed(0)  # the example draws its weights and exploration from the global RNG
    exec(compile(readme_example(), "README.md", "exec"), namespace)
    printed = [
        line for line in capsys.readouterr().out.splitlines() if line.startswith("coverage ")
    ]
    assert len(printed) == 10, printed  # one line per collected batch
    memory = namespace["memory"]
    assert len(memory) > 1_000  # agent transitions: frames x active agents
    weights = memory.sample()["priority_weight"]
    assert weights.std() > 0  # priorities were written back from the TD errors
