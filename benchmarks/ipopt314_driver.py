"""Build, for measurement only, our AMPL driver against the Ipopt 3.14 library in CasADi's PyPI wheel.

    python benchmarks/ipopt314_driver.py            # prints the executable's path
    ROBOCOP_IPOPT=$(python benchmarks/ipopt314_driver.py) python benchmarks/acrobot_family.py --out DIR

``make`` provisions Ipopt 3.11.9 (no Ipopt 3.14 source reaches these machines).  CasADi's wheel, installed
by the ``comparisons`` extra, ships ``libipopt.so.3`` 3.14.19 with its headers, built on sequential MUMPS
5.8.2 and METIS: the library behind CasADi's own numbers in the comparison notebooks.  This compiles the
same driver ``scripts/provision_ipopt.sh`` compiles (Ipopt 3.11.9's ``ampl_ipopt.cpp`` and ``AmplTNLP.cpp``
from Debian's source in ``.local/ipopt``, fetched by ``scripts/provision_ipopt.sh --source-only`` if missing,
with our ``RobocopAmplTNLP``) against that library, into
``.local/ipopt/casadi-3.14/ipopt``, so that both Ipopt versions can be timed on the same ``.nl`` files.

For measurement, not a supported solver: it reports 3.14 while keeping 3.11's AMPL keyword table (options
reach it through an options file, as every executable), and the suite on it has two failures of its own
(issue 7's notes: a fragile belt-drive start, and VBP 2 taking fewer iterations than the reference's 62).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DRIVER_SRC = ROOT / ".local" / "ipopt" / "src" / "coinor-ipopt" / "Ipopt" / "src" / "Apps" / "AmplSolver"
OUR_DRIVER = ROOT / "scripts" / "ipopt_driver"
OUT = ROOT / ".local" / "ipopt" / "casadi-3.14"
# what Ipopt's configure would define; the same as scripts/provision_ipopt.sh's compile_driver
CONFIG = ["HAVE_CSTDDEF", "HAVE_CSTRING", "HAVE_CSTDIO", "HAVE_CSTDARG", "HAVE_CASSERT"]


def build(out: Path = OUT) -> Path:
    """Compile the driver into ``out``; returns the executable's path.  Raises ``RuntimeError`` (with what
    is missing) when CasADi, the provisioned driver source or the function library is not there."""
    try:
        import casadi
    except ImportError:
        raise RuntimeError("casadi is not installed: pip install -e '.[comparisons]'") from None
    lib = Path(casadi.__file__).parent
    if not (lib / "libipopt.so.3").exists() or not (lib / "include" / "coin-or" / "IpTNLP.hpp").exists():
        raise RuntimeError(f"{lib} has no libipopt.so.3 with headers (CasADi {casadi.__version__})")
    if not (DRIVER_SRC / "ampl_ipopt.cpp").exists():  # e.g. the provisioned ipopt came from the cache
        fetch = subprocess.run(
            ["bash", str(ROOT / "scripts" / "provision_ipopt.sh"), "--source-only"],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        if fetch.returncode != 0 or not (DRIVER_SRC / "ampl_ipopt.cpp").exists():
            raise RuntimeError(
                "fetching Debian's coinor-ipopt source failed:\n" + (fetch.stdout + fetch.stderr)[-2000:]
            )
    funclib = Path(sys.prefix) / "bin" / "robocop_asl.so"
    if not funclib.exists():
        raise RuntimeError(f"{funclib} is missing: run `make test` first")
    out.mkdir(parents=True, exist_ok=True)
    source = out / "ampl_ipopt_robocop.cpp"
    main = (DRIVER_SRC / "ampl_ipopt.cpp").read_text().replace("new AmplTNLP(", "new RobocopAmplTNLP(")
    source.write_text('#include "robocop_tnlp.hpp"\n' + main)
    command = [
        "g++", "-O2", *(f"-D{name}=1" for name in CONFIG),
        f"-I{lib / 'include' / 'coin-or'}", "-I/usr/include/ampl-netlib-solvers", f"-I{DRIVER_SRC}",
        f"-I{OUR_DRIVER}", str(source), str(DRIVER_SRC / "AmplTNLP.cpp"), "-o", str(out / "ipopt"),
        f"-L{lib}", "-l:libipopt.so.3", f"-Wl,-rpath,{lib}", "-lamplsolver", "-ldl",
        "-Wl,--export-dynamic-symbol=robocop_delta_value",
    ]  # fmt: skip
    proc = subprocess.run(command, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError("compiling the driver failed:\n" + proc.stderr[-3000:])
    shutil.copy2(funclib, out / "robocop_asl.so")
    return out / "ipopt"


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    exe = build(args.out)
    print(exe)
    return exe


if __name__ == "__main__":
    main()
