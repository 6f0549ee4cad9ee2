"""Rule `chapter`: report/chapter3.tex, a standalone document at the configured page geometry that inputs
report/chapter3_results.tex, compiled to report/chapter3.pdf with pdflatex (twice, for references).

Fails, naming the lines, on an overfull box, an undefined reference or a missing file in the log.
Inputs: the fragment, every figure and table. Outputs: report/chapter3.tex, report/chapter3.pdf.
"""

import shutil
import subprocess
from pathlib import Path

from stereo_uq.pipeline.store import atomic_path
from stereo_uq.report.chapter import check_latex_log, standalone_document


def main(tex_path, pdf_path, page, log_path=None):
    tex_path, pdf_path = Path(tex_path), Path(pdf_path)
    if shutil.which("pdflatex") is None:
        raise RuntimeError("pdflatex is not on the PATH: install TeX Live (Debian: texlive-latex-base "
                           "texlive-latex-recommended) to build report/chapter3.pdf")
    with atomic_path(tex_path) as tmp:
        tmp.write_text(standalone_document(page["text_width_pt"], page["font_size_pt"]))
    for _ in range(2):  # the second pass resolves references
        proc = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex_path.name],
                              cwd=tex_path.parent, capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            raise RuntimeError(f"pdflatex failed on {tex_path}:\n{proc.stdout[-3000:]}")
    log = tex_path.with_suffix(".log").read_text(errors="replace")
    if log_path:
        Path(log_path).write_text(log)
    bad = check_latex_log(log)
    if bad:
        raise RuntimeError(f"{tex_path}: the compiled chapter has {len(bad)} problem(s):\n" + "\n".join(bad[:40]))
    built = tex_path.with_suffix(".pdf")
    if built != pdf_path:
        shutil.move(built, pdf_path)


if "snakemake" in globals():
    main(snakemake.output.tex, snakemake.output.pdf, dict(snakemake.params.page), snakemake.log[0])
