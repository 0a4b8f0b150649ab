"""gnuplot for the results scripts: a script on stdin; skipped with a note when gnuplot is not installed."""
import shutil
import subprocess
import sys


def gnuplot(script):
    if shutil.which("gnuplot") is None:
        print("gnuplot not found: plots skipped", file=sys.stderr)
        return False
    subprocess.run(["gnuplot"], input=script, text=True, check=True)
    return True
