"""Small URDFs written into tmp dirs: the ``kit`` fixture (link, joint, robot, write, chain, BOX)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

BOX = (
    '<inertial><origin xyz="{c} 0.01 0.02"/><mass value="{m}"/>'
    '<inertia ixx="{i}" ixy="0.001" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>'
)


def link(name, m=1.0, c=0.1, i=0.02, extra=""):
    return f'<link name="{name}">{BOX.format(m=m, c=c, i=i) if m is not None else ""}{extra}</link>\n'


def joint(name, parent, child, jtype="revolute", axis="0 0 1", xyz="0.3 0 0", limit=True, extra=""):
    lim = '<limit lower="-2" upper="2" effort="20" velocity="3"/>' if limit is True else (limit or "")
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0.1 0.2 0.3"/><axis xyz="{axis}"/>{lim}{extra}</joint>\n'
    )


def robot(*parts, name="arm"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "".join(parts) + "</robot>\n"


def write(tmp_path, text, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return p


def chain(types, limits=None):
    """base + one link per joint type, joint axes alternating z / y."""
    parts = [link("base", m=None)]
    for k, jt in enumerate(types):
        parts.append(link(f"l{k}", m=1.0 + k, c=0.1 + 0.05 * k))
        lim = True if limits is None else limits[k]
        parts.append(
            joint(
                f"j{k}", "base" if k == 0 else f"l{k - 1}", f"l{k}", jt, ("0 0 1", "0 1 0")[k % 2], limit=lim
            )
        )
    return robot(*parts)


@pytest.fixture
def kit() -> SimpleNamespace:
    """The URDF-writing helpers of this folder's tests."""
    return SimpleNamespace(BOX=BOX, link=link, joint=joint, robot=robot, write=write, chain=chain)
