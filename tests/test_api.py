"""Pin the public names, so that a change to the surface is a deliberate one."""

import contactnet
import contactnet.io
import contactnet.tables

TOP = {
    # data and I/O
    "Box",
    "Dataset",
    "DumpFiles",
    "Snapshot",
    "datasets",
    "iter_read",
    "open",
    "read",
    "write_lammps",
    "to_vtk",
    "plot",
    # position-only data and MDAnalysis
    "find_contacts",
    "from_mdanalysis",
    # errors
    "ContactnetError",
    "DataError",
    "DumpParseError",
    "FormatError",
    "ParameterError",
    "SchemaVersionError",
    "ValidationError",
    # warnings
    "ContactnetWarning",
    "NoWallsWarning",
    "SkippedFramesWarning",
    # the network and analyses
    "LinearityNetwork",
    "ClusterSweep",
    "PercolationResult",
    "percolation",
    "mean_force",
    "force_correlation",
    "force_distribution",
    "force_response",
    "cluster_orientation",
    "wall_profile",
    "max_linearity_path",
    "map_configs",
    "force_percolation",
    "stress_tensor",
    "fabric_tensor",
    "alignment",
    "finite_size_scaling",
    "rgg",
    "rgg_ensemble",
    "force_chains",
    "ForceChains",
    "chain_overlap",
    "ChainOverlap",
    "shuffle_forces",
    # the result classes (every one a contactnet.Result)
    "Result",
    "Alignment",
    "ClusterOrientation",
    "Fabric",
    "ForceCorrelation",
    "ForceDistribution",
    "ForcePaths",
    "ForceResponse",
    "MeanForce",
    "ScalingResult",
    "WallProfile",
    # the built-in DEM (a subpackage)
    "dem",
    "__version__",
}


def test_top_level_names():
    assert set(contactnet.__all__) == TOP
    for name in TOP:
        assert hasattr(contactnet, name), name


def test_tables_names():
    assert set(contactnet.tables.__all__) == {
        "CONTACTS",
        "FRAMES",
        "MANIFEST",
        "PARTICLES",
        "SCHEMA_VERSION",
        "Box",
        "Dataset",
        "Snapshot",
        "TableSpec",
        "WALL_SIDE_RULE",
        "open_dataset",
        # helpers the readers share with the tables layer
        "IdLookup",
        "id_rows",
        "is_manifest",
        "find_contacts",
        "free_surface_spec",
        "box_from_dimensions",
        "require_mdanalysis",
    }


def test_io_names_include_read_and_registry():
    assert {"read", "iter_read", "FORMATS", "register_format", "ReaderFormat"} <= set(
        contactnet.io.__all__
    )
    assert "parquet" in contactnet.io.FORMATS


def test_datasets_accessor():
    assert set(contactnet.datasets.__all__) == {"describe", "load", "names", "options", "path"}
    assert "lattice-2d" in contactnet.datasets.names()
    assert contactnet.datasets.path("lattice-2d").is_dir()


def test_analysis_names_match_the_top_level():
    import contactnet.analysis

    assert set(contactnet.analysis.__all__) <= TOP


def test_result_classes_share_the_base():
    import contactnet as cn

    for name in (
        "Alignment",
        "ClusterOrientation",
        "Fabric",
        "ForceCorrelation",
        "ForceDistribution",
        "ForcePaths",
        "ForceResponse",
        "MeanForce",
        "ScalingResult",
        "WallProfile",
    ):
        assert issubclass(getattr(cn, name), cn.Result), name
