"""What the real run (`make test-docker`, tests/docker/check_stack.py) cannot see: static
checks of docker/ and its helper scripts run for real, with no Docker engine.

`make test-docker` (also in .ci/run) builds both images, brings the stack up and uses it as a
person would, so that the files parse, every COPY source exists and is in the build context,
sati-core is built and links no VTK, and the health checks pass is proven there. Checked here:
the security properties a working stack would not reveal (only the GUI's port published, on
loopback; the core only on an internal network; non-root users with their own group; the token
passed through, never written), that the package lists exist once, that the core's build stage
builds nothing but sati-core, that the build contexts leave out build/, .venv/ and .git/, and
that the health checks *fail* when they should (a stopped core, a non-ZeroMQ listener, a GUI
that refuses the token, no GUI at all)."""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import socket
import subprocess
import sys
import threading
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from sati.cli import core_cmd
from sati.cli.main import build_parser
from testsupport import REPO, wait_until

yaml = pytest.importorskip("yaml", reason="PyYAML is needed to parse the compose files")

DOCKER = REPO / "docker"
COMPOSE = DOCKER / "compose.yaml"
ROOT_COMPOSE = REPO / "compose.yaml"
APT_LIST = REPO / "scripts" / "apt-packages.txt"
CORE_PORT = urllib.parse.urlsplit(core_cmd.DEFAULT_ENDPOINT).port


# --- a small Dockerfile reader ----------------------------------------------------------------

@dataclass
class Instruction:
    keyword: str  # upper case: FROM, RUN, COPY, ...
    text: str     # the arguments, continuation lines joined

    def words(self) -> list[str]:
        """The arguments in exec (JSON) form or split as a shell would."""
        stripped = self.text.strip()
        return json.loads(stripped) if stripped.startswith("[") else shlex.split(stripped)


@dataclass
class Stage:
    name: str
    base: str
    instructions: list[Instruction] = field(default_factory=list)

    def all(self, keyword: str) -> list[Instruction]:
        return [i for i in self.instructions if i.keyword == keyword]

    def last(self, keyword: str) -> Instruction | None:
        found = self.all(keyword)
        return found[-1] if found else None


def read_dockerfile(path: Path) -> list[Stage]:
    """The stages of a Dockerfile: comments dropped, continuation lines joined."""
    stages: list[Stage] = []
    logical: list[str] = []
    current = ""
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if line.startswith("#") or (not line and not current):
            continue  # a comment line (also inside a continued instruction) or a blank line
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        logical.append(current + line)
        current = ""
    assert not current, f"{path}: the last instruction ends with a line continuation"
    for line in logical:
        keyword, _, text = line.partition(" ")
        instruction = Instruction(keyword.upper(), text.strip())
        if instruction.keyword == "ARG" and not stages:
            continue  # a global ARG (see global_args)
        if instruction.keyword == "FROM":
            words = instruction.words()
            name = words[2] if len(words) >= 3 and words[1].upper() == "AS" else str(len(stages))
            stages.append(Stage(name=name, base=words[0]))
        else:
            assert stages, f"{path}: {instruction.keyword} before the first FROM"
            stages[-1].instructions.append(instruction)
    return stages


def global_args(path: Path) -> dict[str, str]:
    """ARG defaults declared before the first FROM."""
    out = {}
    for line in path.read_text().splitlines():
        if line.startswith("FROM"):
            break
        if line.startswith("ARG "):
            name, _, value = line[4:].partition("=")
            out[name.strip()] = value.strip()
    return out


def arg_default(stage: Stage, name: str) -> str:
    for instruction in stage.all("ARG"):
        key, _, value = instruction.text.partition("=")
        if key.strip() == name:
            return shlex.split(value)[0] if value.strip() else ""
    raise AssertionError(f"stage {stage.name} declares no ARG {name}")


def copies(stage: Stage) -> list[tuple[dict[str, str], list[str], str]]:
    """(flags, sources, destination) of every COPY of a stage."""
    out = []
    for instruction in stage.all("COPY"):
        words = instruction.words() if not instruction.text.startswith("--") else None
        if words is None:
            flags, rest = {}, instruction.text
            while rest.startswith("--"):
                flag, _, rest = rest.partition(" ")
                key, _, value = flag[2:].partition("=")
                flags[key] = value
                rest = rest.strip()
            words = Instruction("COPY", rest).words()
        else:
            flags = {}
        out.append((flags, words[:-1], words[-1]))
    return out


def apt_get_installs(stage: Stage) -> list[str]:
    """Package names given literally to `apt-get install` in a stage's RUN instructions (also
    through docker/with-build-ca.sh)."""
    names = []
    for instruction in stage.all("RUN"):
        lexer = shlex.shlex(instruction.text, posix=True, punctuation_chars=";&|<>()")
        lexer.whitespace_split = True
        command: list[str] = []
        for token in [*lexer, ";"]:
            if token not in ("&&", "||", ";", "|"):
                command.append(token)
                continue
            while command and (command[0].startswith("--mount=") or command[0].endswith("/with-build-ca.sh")):
                command = command[1:]  # RUN's mount flag and the CA wrapper run apt-get unchanged
            if command[:1] == ["apt-get"] and "install" in command:
                after = command[command.index("install") + 1:]
                names += [w for w in after if not w.startswith("-")]
            command = []
    return names


def apt_list() -> list[str]:
    """scripts/apt-packages.txt as scripts/install_apt.sh reads it."""
    out = []
    for line in APT_LIST.read_text().splitlines():
        name = re.sub(r"\s", "", line.split("#", 1)[0])
        if name:
            out.append(name)
    return out


# --- compose ---------------------------------------------------------------------------------

def compose() -> dict:
    return yaml.safe_load(COMPOSE.read_text())


def interpolate(text: str) -> str:
    """Compose's ${VAR:-default} with the defaults, as for a user who sets nothing."""
    def replace(match: re.Match) -> str:
        assert match.group(2) is not None, f"{match.group(0)} has no default"
        return match.group(2)
    return re.sub(r"\$\{(\w+):-([^}]*)\}", replace, text)


def service(name: str) -> dict:
    return compose()["services"][name]


def dockerfile_of(name: str) -> Path:
    build = service(name)["build"]
    return (COMPOSE.parent / build["context"] / build["dockerfile"]).resolve()



def run_parser() -> argparse.ArgumentParser:
    """The `sati run` subparser, or a skip while that command is not part of the tree."""
    for action in build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction) and "run" in action.choices:
            return action.choices["run"]
    pytest.skip("`sati run` is not installed yet (sati.cli.run_cmd): cannot check the app's command")


def run_default(dest: str):
    for action in run_parser()._actions:
        if action.dest == dest:
            return action.default
    raise AssertionError(f"`sati run` has no option for {dest}")


def _glob_regex(glob: str) -> re.Pattern:
    """A .dockerignore glob as a regex: ``**/`` any directories, ``*`` and ``?`` within one."""
    out = ""
    i = 0
    while i < len(glob):
        if glob.startswith("**/", i):
            out, i = out + "(?:.*/)?", i + 3
        elif glob[i] == "*":
            out, i = out + "[^/]*", i + 1
        elif glob[i] == "?":
            out, i = out + "[^/]", i + 1
        else:
            out, i = out + re.escape(glob[i]), i + 1
    return re.compile(out)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_only_the_gui_port_is_published_and_on_loopback_by_default():
    port = run_default("port")
    assert "ports" not in service("core"), "the core's port must stay on the compose network"
    published = [interpolate(p) for p in service("app")["ports"]]
    assert published == [f"127.0.0.1:{port}:{port}"]
    for name, spec in compose()["services"].items():
        assert spec.get("network_mode") != "host", f"{name} must not use the host network"


def test_the_core_is_only_on_an_internal_network_shared_with_the_app():
    networks = compose()["networks"]
    assert "ports" not in service("core"), "the core's port must stay on the compose network"
    assert service("core")["networks"] == ["core"]
    assert networks["core"]["internal"] is True
    assert "core" in service("app")["networks"]
    assert service("core")["expose"] == [str(CORE_PORT)]


def test_the_app_gets_the_access_token_from_sati_token():
    environment = service("app")["environment"]
    assert environment == ["SATI_TOKEN"], "passed through from the shell, never a value in the file"
    run_cmd = REPO / "python" / "sati" / "cli" / "run_cmd.py"
    if not run_cmd.is_file():
        pytest.skip("`sati run` (sati/cli/run_cmd.py) is not in the tree yet: cannot check SATI_TOKEN")
    gui = REPO / "python" / "sati" / "gui"
    sources = run_cmd.read_text() + "".join(p.read_text() for p in gui.rglob("*.py"))
    assert "SATI_TOKEN" in sources, "`sati run` must take the GUI's access token from SATI_TOKEN"


def test_restart_policies_and_hardening():
    for name in ("core", "app"):
        spec = service(name)
        assert spec["restart"] in ("unless-stopped", "always", "on-failure")
        assert spec["cap_drop"] == ["ALL"]
        assert "no-new-privileges:true" in spec["security_opt"]
        assert "privileged" not in spec
    assert service("app")["depends_on"] == {"core": {"condition": "service_healthy"}}


# --- the images ----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["core", "app"])
def test_images_are_debian_12_and_run_as_a_non_root_user(name):
    path = dockerfile_of(name)
    assert global_args(path)["DEBIAN_IMAGE"] == "debian:bookworm-slim"
    stages = read_dockerfile(path)
    assert all(s.base == "${DEBIAN_IMAGE}" for s in stages)
    final = stages[-1]
    user = final.last("USER").text.split(":")[0]
    assert user not in ("root", "0"), f"{name} runs as root"
    assert "user" not in service(name), "compose must not override the image's user"
    created = [i.text for i in final.all("RUN") if "useradd" in i.text]
    assert created and re.search(rf"useradd\b.*\b{user}\b", created[0]), f"{user} is never created"
    uid = re.search(r"--uid (\d+)", created[0])
    assert uid and int(uid.group(1)) >= 1000
    # A regular user (not --system: its uid is above SYS_UID_MAX) whose group has the same id.
    assert "--system" not in created[0]
    assert re.search(rf"groupadd --gid {uid.group(1)} {user}\b", created[0]), "the group must have the uid"
    assert re.search(rf"install -d -o {user} -g {user}\b.* /home/{user}/\.cache\b", created[0]), \
        f"/home/{user}/.cache must be owned by {user}"
    after_user = final.instructions[final.instructions.index(final.last("USER")):]
    assert [i.keyword for i in after_user].count("USER") == 1, "a second USER could switch back"


def test_the_core_build_installs_the_apt_list_less_the_non_cpp_packages(tmp_path):
    build = read_dockerfile(dockerfile_of("core"))[0]
    excluded = arg_default(build, "SATI_APT_NOT_FOR_CORE").split()
    wanted = apt_list()
    assert set(excluded) <= set(wanted), "the exclusions must name packages of the list"
    cmake = "".join(p.read_text() for p in [REPO / "CMakeLists.txt", *(REPO / "cpp").rglob("CMakeLists.txt")])
    assert not re.search(r"find_package\(\s*Python", cmake), "the C++ build uses Python: keep python3-dev"
    assert {s for flags, srcs, _ in copies(build) for s in srcs} >= {
        "scripts/apt-packages.txt", "scripts/install_apt.sh"}
    # Run the Dockerfile's own filter command on the real list, in a scratch directory.
    [filter_run] = [i.text for i in build.all("RUN") if i.text.startswith("sed ")
                    and "> /tmp/sati/core-build-packages.txt" in i.text]
    (tmp_path / "apt-packages.txt").write_text(APT_LIST.read_text())
    subprocess.run(["bash", "-o", "pipefail", "-c", filter_run.replace("/tmp/sati/", f"{tmp_path}/")],
                   check=True, env={**os.environ, "SATI_APT_NOT_FOR_CORE": " ".join(excluded)})
    installed = (tmp_path / "core-build-packages.txt").read_text().split()
    assert installed == [p for p in wanted if p not in excluded]
    assert any("install_apt.sh /tmp/sati/core-build-packages.txt" in i.text for i in build.all("RUN"))
    assert apt_get_installs(build) == [], "the build stage installs the list only through install_apt.sh"
    # The empty stand-ins replace dependencies of the list's packages, never a package of the list.
    stubs = [spec.split("=", 1)[0] for spec in arg_default(build, "SATI_APT_STUBS").split()]
    assert stubs and not set(stubs) & set(wanted), "a package of the list must be installed for real"


def test_literal_apt_packages_are_all_in_the_apt_list():
    wanted = set(apt_list())
    for name in ("core", "app"):
        for stage in read_dockerfile(dockerfile_of(name)):
            extra = set(apt_get_installs(stage)) - wanted
            assert not extra, f"{name} stage {stage.name} installs {extra}, not in {APT_LIST}"
    app = read_dockerfile(dockerfile_of("app"))
    assert "python3-venv" in apt_get_installs(app[-1])


def test_the_core_build_command_builds_only_sati_core_without_tests():
    """The real run proves sati-core gets built and copied, and the build stage's own guard
    that it links no VTK; not that the stage compiles nothing else (only slower)."""
    build, _ = read_dockerfile(dockerfile_of("core"))
    [cmake] = [i.text for i in build.all("RUN") if "cmake -S" in i.text]
    assert "cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSATI_BUILD_TESTS=OFF" in cmake
    assert "cmake --build build --target sati-core" in cmake
    assert re.search(r"option\(SATI_BUILD_TESTS\b", (REPO / "CMakeLists.txt").read_text())


@pytest.mark.parametrize("name", ["core", "app"])
def test_the_build_contexts_leave_out_the_local_build_venv_and_git(name):
    """The real build proves every COPY source is in the context; not that the context is small."""
    path = dockerfile_of(name)
    patterns = [line.strip() for line in Path(f"{path}.dockerignore").read_text().splitlines()
                if line.strip() and not line.startswith("#")]

    def excluded(rel: str) -> bool:
        """Docker's rule: the last pattern matching the path or one of its parents wins."""
        parts = rel.split("/")
        prefixes = ["/".join(parts[:n]) for n in range(1, len(parts) + 1)]
        result = False
        for pattern in patterns:
            regex = _glob_regex(pattern.lstrip("!").rstrip("/"))
            if any(regex.fullmatch(p) for p in prefixes):
                result = not pattern.startswith("!")
        return result

    for rel in ("build/cpp/sati-core", ".venv/bin/python", ".git/HEAD"):
        assert excluded(rel), f"{name}: {rel} would be sent to the build"


# --- the helper scripts, run for real ------------------------------------------------------------

def _healthcheck(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*args], capture_output=True, text=True, timeout=20, check=False,
                          env={**os.environ, **(env or {})})


def test_the_core_health_check_passes_on_a_real_core_and_fails_once_it_stopped():
    from sati.core import find_core_binary
    from sati.errors import CoreUnavailable

    try:
        binary = find_core_binary()
    except CoreUnavailable as e:
        pytest.skip(str(e))
    port = free_port()
    command = service("core")["command"]
    i = command.index("--endpoint")
    args = [*command[:i + 1], f"tcp://127.0.0.1:{port}", *command[i + 2:]]  # loopback, not 0.0.0.0
    script = str(DOCKER / "core-healthcheck.sh")
    process = subprocess.Popen([str(binary), *args, "--parent-pid", str(os.getpid())],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert wait_until(lambda: _healthcheck(script, str(port)).returncode == 0, timeout=15), \
            "the health check never passed on a running core"
    finally:
        process.terminate()
        process.wait(timeout=10)
    result = _healthcheck(script, str(port))
    assert result.returncode != 0 and "nothing listens" in result.stderr


def test_the_core_health_check_fails_on_a_listener_that_is_not_zeromq():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()

        def answer_http() -> None:
            connection, _ = server.accept()
            with connection:
                connection.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")

        thread = threading.Thread(target=answer_http, daemon=True)
        thread.start()
        result = _healthcheck(str(DOCKER / "core-healthcheck.sh"), str(server.getsockname()[1]))
        thread.join(timeout=5)
    assert result.returncode != 0 and "no ZMTP 3 greeting" in result.stderr


def test_the_app_health_check_passes_on_the_real_gui_and_fails_on_a_wrong_token():
    from gui.gui_support import engine_session, gui_server

    script = str(DOCKER / "app-healthcheck.py")
    with engine_session() as session, gui_server(session, token="s3cret-token") as server:
        port = str(server.policy.port)
        ok = _healthcheck(sys.executable, script, port, env={"SATI_TOKEN": "s3cret-token"})
        assert ok.returncode == 0 and "SATI_TOKEN accepted" in ok.stdout, ok.stderr
        wrong = _healthcheck(sys.executable, script, port, env={"SATI_TOKEN": "another-token"})
        assert wrong.returncode == 1 and "was refused: HTTP 403" in wrong.stderr
        # Without SATI_TOKEN the check cannot know the GUI's token, and says so.
        unset = _healthcheck(sys.executable, script, port, env={"SATI_TOKEN": ""})
        assert unset.returncode == 0 and "SATI_TOKEN unset" in unset.stdout, unset.stderr
    down = _healthcheck(sys.executable, script, port, env={"SATI_TOKEN": "s3cret-token"})
    assert down.returncode == 1 and "no answer from the GUI" in down.stderr
