"""Submit, watch and fetch orbitlab jobs over gRPC."""

from __future__ import annotations

import enum
import json
import math
import re
from typing import Callable, Iterator, Mapping, Optional, Union

import grpc
from google.protobuf import json_format

from orbitlab.v1 import orbitlab_pb2 as pb
from orbitlab.v1 import orbitlab_pb2_grpc as pb_grpc

TERMINAL_STATES = frozenset(
    {pb.JOB_STATE_SUCCEEDED, pb.JOB_STATE_FAILED, pb.JOB_STATE_CANCELLED}
)

SpecLike = Union[pb.JobSpec, Mapping, str]


class OrbitlabError(Exception):
    """A call the server refused; `code` is the gRPC status code, `message` its reason, `fields`
    the (path, message) of each rejected field when it names some."""

    def __init__(self, code: grpc.StatusCode, message: str, fields=()):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.fields = list(fields)


class SpecError(OrbitlabError, ValueError):
    """A job spec refused by the server's validation or the client's parsing; `fields` lists
    the JSON path of each rejected field ("orbit.eccentricity") with the reason."""

    def __str__(self):
        lines = [f"{self.code.name}: the job spec has {len(self.fields)} error(s)"]
        lines += [f"  {path or '(spec)'}: {reason}" for path, reason in self.fields]
        return "\n".join(lines)


_BAD_REQUEST = "type.googleapis.com/google.rpc.BadRequest"


def _error(error: grpc.RpcError) -> OrbitlabError:
    """The refusal as an exception: the fields come from the rich status details
    (grpc-status-details-bin: google.rpc.Status with a google.rpc.BadRequest)."""
    fields = []
    for key, value in (error.trailing_metadata() or ()):
        if key != "grpc-status-details-bin":
            continue
        status = pb.ErrorStatus.FromString(value)
        for detail in status.details:
            if detail.type_url == _BAD_REQUEST:
                fields += [(v.field, v.description) for v in pb.FieldErrors.FromString(detail.value).field_violations]
    if fields and error.code() == grpc.StatusCode.INVALID_ARGUMENT:
        return SpecError(error.code(), error.details(), fields)
    return OrbitlabError(error.code(), error.details(), fields)


def _spec(spec: SpecLike) -> pb.JobSpec:
    if isinstance(spec, pb.JobSpec):
        return spec
    if isinstance(spec, str):
        spec = json.loads(spec)
    message = pb.JobSpec()
    try:
        json_format.ParseDict(spec, message)
    except json_format.ParseError as error:
        # 'Message type "orbitlab.v1.OrbitScenario" has no field named "perigee_km" at "JobSpec.orbit".'
        text = str(error).split("\n")[0]
        where = re.search(r'at "JobSpec\.?([^"]*)"', text)
        named = re.search(r'field named "([^"]+)"', text)
        path = ".".join(p for p in ((where.group(1) if where else ""), (named.group(1) if named else "")) if p)
        raise SpecError(grpc.StatusCode.INVALID_ARGUMENT, text, [(path, text)]) from None
    return message


def state_name(state: int) -> str:
    """SUCCEEDED for pb.JOB_STATE_SUCCEEDED (3), and so on."""
    return pb.JobState.Name(state).removeprefix("JOB_STATE_")


# The job states by name, equal to the proto's numbers: JobState.SUCCEEDED == pb.JOB_STATE_SUCCEEDED.
JobState = enum.IntEnum("JobState", {state_name(v.number): v.number for v in pb.JobState.DESCRIPTOR.values})
JobState.__str__ = lambda self: self.name


class _Wrapped:
    """A protobuf message with a few conveniences; every field and method of the message is
    reachable as before, and `.message` is the message itself."""

    def __init__(self, message):
        object.__setattr__(self, "message", message)

    def __getattr__(self, name):
        return getattr(self.message, name)

    def __eq__(self, other):
        return self.message == getattr(other, "message", other)

    def __hash__(self):
        return hash(self.message.SerializeToString())


class Job(_Wrapped):
    """A pb.Job whose `state` is a JobState (prints SUCCEEDED, not 3)."""

    @property
    def state(self) -> JobState:
        return JobState(self.message.state)

    def __repr__(self):
        return f"Job(id={self.message.id!r}, state={self.state.name}, progress={self.message.progress:.3f})"


class Result(_Wrapped):
    """A pb.Result with its samples as arrays, each column with its unit."""

    def columns_with_units(self) -> list:
        """(name, unit) of each column, as the engine writes units ("km", "m/s^2", "1")."""
        return [(c.name, c.unit) for c in self.message.columns]

    def abscissa_with_unit(self) -> tuple:
        """What t holds: ("t", "s") for time, else the result's abscissa (e.g. ("theta0", "deg"))."""
        a = self.message.abscissa
        return (a.name, a.unit) if self.message.HasField("abscissa") else ("t", "s")

    def to_numpy(self):
        """(t, values, columns): t as a float array of n samples, values as n x m, columns the m
        (name, unit) pairs. NaN stays NaN (an undefined value, e.g. a mean before its window)."""
        import numpy as np

        samples = self.message.samples
        t = np.fromiter((s.t_s for s in samples), dtype=float, count=len(samples))
        width = len(self.message.columns)
        values = np.array([list(s.values) for s in samples], dtype=float).reshape(len(samples), width)
        return t, values, self.columns_with_units()

    def to_pandas(self):
        """A DataFrame indexed by t (or the abscissa), one column a quantity, named "name [unit]";
        the units are also in `frame.attrs["units"]`. Needs pandas (python3-pandas)."""
        try:
            import pandas as pd
        except ImportError as error:
            raise ImportError("Result.to_pandas needs pandas (Debian: python3-pandas)") from error
        t, values, columns = self.to_numpy()
        name, unit = self.abscissa_with_unit()
        frame = pd.DataFrame(values, columns=[f"{n} [{u}]" for n, u in columns],
                             index=pd.Index(t, name=f"{name} [{unit}]"))
        frame.attrs["units"] = dict(columns)
        frame.attrs["partial"] = self.message.partial
        return frame

    def summary_dict(self) -> dict:
        """name -> (value, unit) of every summary metric."""
        return {m.name: (m.value, m.unit) for m in self.message.summary}

    def __repr__(self):
        return (f"Result(job_id={self.message.job_id!r}, samples={len(self.message.samples)}, "
                f"columns={len(self.message.columns)}, partial={self.message.partial})")


def to_dict(message) -> dict:
    return json_format.MessageToDict(
        getattr(message, "message", message), preserving_proto_field_name=True, including_default_value_fields=True
    )


MAX_RESULT_BYTES = 512 * 1024 * 1024


class OrbitlabClient:
    """A thin, typed wrapper of JobService. Every method raises OrbitlabError on refusal."""

    def __init__(self, target: str = "127.0.0.1:50051", timeout_s: float = 30.0,
                 token: Optional[str] = None, tls_ca: Optional[bytes] = None):
        """token: the bearer token of a server started with --tokens (sent as `authorization`
        metadata). tls_ca: PEM root certificate(s) of a server started with --tls-cert."""
        self.target = target
        self.timeout_s = timeout_s
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        # A stored result can hold up to the server's sample limit (200 000 rows by default) of
        # many columns: far past gRPC's default 4 MB for a received message.
        options = [("grpc.max_receive_message_length", MAX_RESULT_BYTES)]
        if tls_ca is not None:
            credentials = grpc.ssl_channel_credentials(root_certificates=tls_ca)
            self._channel = grpc.secure_channel(target, credentials, options=options)
        else:
            self._channel = grpc.insecure_channel(target, options=options)
        self._stub = pb_grpc.JobServiceStub(self._channel)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "OrbitlabClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _call(self, method, request):
        try:
            return method(request, timeout=self.timeout_s, metadata=self._metadata)
        except grpc.RpcError as error:
            raise _error(error) from None

    def submit(self, spec: SpecLike) -> Job:
        return Job(self._call(self._stub.SubmitJob, pb.SubmitJobRequest(spec=_spec(spec))))

    def get(self, job_id: str) -> Job:
        return Job(self._call(self._stub.GetJob, pb.GetJobRequest(id=job_id)))

    def list(self, state: Optional[str] = None, page_size: int = 50,
             page_token: str = "", kind: str = "", name_prefix: str = "") -> pb.ListJobsResponse:
        """Newest first; kind ("orbit", ...) and name_prefix (spec.name begins with it) filter."""
        request = pb.ListJobsRequest(page_size=page_size, page_token=page_token,
                                     kind=kind, name_prefix=name_prefix)
        if state:
            name = state if state.startswith("JOB_STATE_") else "JOB_STATE_" + state.upper()
            request.state = pb.JobState.Value(name)
        return self._call(self._stub.ListJobs, request)

    def cancel(self, job_id: str) -> Job:
        return Job(self._call(self._stub.CancelJob, pb.CancelJobRequest(id=job_id)))

    def delete(self, job_id: str) -> None:
        """Deletes a finished job and its result (FAILED_PRECONDITION while it is queued or running)."""
        self._call(self._stub.DeleteJob, pb.DeleteJobRequest(id=job_id))

    def result(self, job_id: str) -> Result:
        return Result(self._call(self._stub.GetResult, pb.GetResultRequest(id=job_id)))

    def export(self, job_id: str, fmt: str = "csv", frame: str = "EME2000") -> bytes:
        """The result as the server formats it: "csv", "oem" (CCSDS OEM 3.0, orbit jobs), "aem"
        (CCSDS AEM 2.0, full-model attitude jobs), "czml" (CesiumJS, both) or "summary_csv"
        (the summary, one metric a row); the CCSDS files in
        `frame` (EME2000, GCRF, or MOD: the engine's own mean equator and equinox of the job's
        epoch)."""
        formats = {"csv": pb.EXPORT_FORMAT_CSV, "oem": pb.EXPORT_FORMAT_OEM, "aem": pb.EXPORT_FORMAT_AEM,
                   "czml": pb.EXPORT_FORMAT_CZML, "summary_csv": pb.EXPORT_FORMAT_SUMMARY_CSV}
        frames = {"EME2000": pb.EXPORT_FRAME_EME2000, "GCRF": pb.EXPORT_FRAME_GCRF, "MOD": pb.EXPORT_FRAME_MOD}
        if fmt not in formats:
            raise ValueError(f"format must be one of {sorted(formats)}")
        if frame not in frames:
            raise ValueError(f"frame must be one of {sorted(frames)}")
        request = pb.ExportResultRequest(id=job_id, format=formats[fmt], frame=frames[frame])
        return self._call(self._stub.ExportResult, request).content

    def presets(self) -> list:
        return list(self._call(self._stub.ListPresets, pb.ListPresetsRequest()).presets)

    def preset(self, name: str) -> pb.Preset:
        """One preset by name (its `spec` is a JobSpec to submit as is)."""
        for preset in self.presets():
            if preset.name == name:
                return preset
        raise OrbitlabError(grpc.StatusCode.NOT_FOUND, f'no preset "{name}"')

    def watch(self, job_id: str) -> Iterator[pb.JobEvent]:
        """Events of a job: what was already produced first, then live, until it finishes."""
        try:
            for event in self._stub.WatchJob(pb.WatchJobRequest(id=job_id), metadata=self._metadata):
                yield event
        except grpc.RpcError as error:
            raise _error(error) from None

    def wait(self, job_id: str,
             on_event: Optional[Callable[[pb.JobEvent], None]] = None) -> Job:
        """Follows the job's stream to its end and returns the final status."""
        last = None
        for event in self.watch(job_id):
            if on_event:
                on_event(event)
            if event.HasField("status"):
                last = event.status
        return Job(last) if last is not None else self.get(job_id)

    def health(self) -> str:
        """The standard grpc.health.v1 check of the whole server: SERVING, NOT_SERVING, ..."""
        check = self._channel.unary_unary(
            "/grpc.health.v1.Health/Check",
            request_serializer=lambda _: b"",  # HealthCheckRequest{service: ""}
            response_deserializer=lambda data: data,
        )
        try:
            response = check(None, timeout=self.timeout_s)
        except grpc.RpcError as error:
            raise OrbitlabError(error.code(), error.details()) from None
        # HealthCheckResponse{status = 1}: field 1, varint.
        status = response[1] if len(response) >= 2 and response[0] == 0x08 else 0
        return {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}.get(
            status, str(status))
