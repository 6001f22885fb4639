"""ament_python package: the same setup.py serves `colcon build` and `pip install`."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "curinav_ros"

# The one place the Python dependencies are declared.
INSTALL_REQUIRES = [
    "ros-jazzy-rclpy[fastrtps]",
    "ros-jazzy-common-interfaces",
    "torch==2.13.0",  # exactly: the CPU build on this disk; other specs pull CUDA
    "numpy",
    "pymunk",
    "numba",
    "gymnasium",
    "pyyaml",
    "matplotlib",
    "tqdm",
]
TEST_REQUIRES = ["pytest", "ruff"]

ENTRY_POINTS = {
    "curinav": "curinav_ros.cli.main:main",
}


def data_files() -> list[tuple[str, list[str]]]:
    files = [
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/maps", sorted(glob("maps/*.yaml") + glob("maps/*.pgm"))),
    ]
    for sub in sorted({p.rsplit("/", 1)[0] for p in glob("config/**/*.yaml", recursive=True)}):
        files.append((f"share/{PACKAGE}/{sub}", sorted(glob(f"{sub}/*.yaml"))))
    return files


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["models/*.pt"]},
    data_files=data_files(),
    install_requires=INSTALL_REQUIRES,
    extras_require={"test": TEST_REQUIRES},
    python_requires=">=3.10",
    zip_safe=False,
    maintainer="curinav_ros developers",
    maintainer_email="dev@curinav.local",
    description="Curiosity-driven mapless navigation (A3C + ICM) for ROS 2",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{k} = {v}" for k, v in ENTRY_POINTS.items()]},
)
