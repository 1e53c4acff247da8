"""``rocnet models``: list registered versions, move aliases, register the shipped weights.

    rocnet models list [NAME]
    rocnet models promote NAME VERSION [--alias champion]
    rocnet models import-pretrained [--name rocnet-pretrained] [--alias pretrained]

The tracking URI is ``MLFLOW_TRACKING_URI``, else the local sqlite store.
"""

from __future__ import annotations

import argparse
import sys

from rocnet.registry import default_tracking, import_pretrained, list_versions, promote


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="models_command", required=True, metavar="ACTION")
    q = sub.add_parser("list", help="versions and aliases")
    q.add_argument("name", nargs="?")
    q = sub.add_parser("promote", help="point an alias at a version")
    q.add_argument("name")
    q.add_argument("version", type=int)
    q.add_argument("--alias", default="champion")
    q = sub.add_parser("import-pretrained", help="register the shipped weights as a version")
    q.add_argument("--name", default="rocnet-pretrained")
    q.add_argument("--alias", default="pretrained")


def main(args: argparse.Namespace) -> int:
    default_tracking()
    if args.models_command == "import-pretrained":
        version = import_pretrained(args.name, args.alias)
        print(
            f"{args.name} v{version} @{args.alias}: the shipped pretrained weights "
            f"(models:/{args.name}@{args.alias})"
        )
        return 0
    if args.models_command == "promote":
        promote(args.name, args.version, args.alias)
        print(f"{args.name}@{args.alias} -> version {args.version}")
        return 0
    rows = list_versions(args.name)
    for r in rows:
        aliases = ", ".join("@" + a for a in r["aliases"])
        print(f"{r['name']}  v{r['version']}  {aliases:20s}  run {r['run_id']}")
    if not rows:
        print("no registered models", file=sys.stderr)
    return 0
