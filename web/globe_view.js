// The orbit on a 3D globe: CesiumJS (vendored, loaded only when asked) drawing the job's CZML
// export - the craft with its path, the time slider of the CZML's clock - over the Natural Earth
// II imagery Cesium ships, plus the ground track and a start marker. Nothing comes from the
// network: Cesium's default imagery and terrain (Cesium ion, Bing) are configured away.

const CESIUM_BASE = 'vendor/cesium/';

let loading = null;
function loadCesium() {
  if (window.Cesium) return Promise.resolve(window.Cesium);
  if (!loading) {
    window.CESIUM_BASE_URL = new URL(CESIUM_BASE, document.baseURI).href;
    loading = new Promise((resolve, reject) => {
      const css = document.createElement('link');
      css.rel = 'stylesheet';
      css.href = `${CESIUM_BASE}Widgets/widgets.css`;
      document.head.append(css);
      const script = document.createElement('script');
      script.src = `${CESIUM_BASE}Cesium.js`;
      script.onload = () => resolve(window.Cesium);
      script.onerror = () => reject(new Error('CesiumJS could not be loaded'));
      document.head.append(script);
    });
  }
  return loading;
}

export class GlobeView {
  constructor(container) {
    this.container = container;
    this.viewer = null;
  }

  // czml: the parsed CZML document of an orbit or full-model attitude job.
  async show(czml) {
    const Cesium = await loadCesium();
    this.destroy();
    const imagery = await Cesium.TileMapServiceImageryProvider.fromUrl(
      Cesium.buildModuleUrl('Assets/Textures/NaturalEarthII'));
    const viewer = new Cesium.Viewer(this.container, {
      baseLayer: new Cesium.ImageryLayer(imagery),
      terrainProvider: new Cesium.EllipsoidTerrainProvider(),
      baseLayerPicker: false, geocoder: false, homeButton: false, sceneModePicker: false,
      navigationHelpButton: false, fullscreenButton: false, infoBox: false, selectionIndicator: false,
      animation: true, timeline: true, shouldAnimate: false, requestRenderMode: true,
      // Kept after each frame, so the picture can be read back (a test, a PNG export).
      contextOptions: { webgl: { preserveDrawingBuffer: true } },
    });
    this.viewer = viewer;
    const source = await Cesium.CzmlDataSource.load(czml);
    await viewer.dataSources.add(source);
    const craft = source.entities.values.find((e) => e.position);
    if (!craft) throw new Error('the CZML has no positioned object');
    const clock = source.clock;
    if (clock) {
      viewer.clock.startTime = clock.startTime.clone();
      viewer.clock.stopTime = clock.stopTime.clone();
      viewer.clock.currentTime = clock.startTime.clone();
      viewer.timeline.zoomTo(clock.startTime, clock.stopTime);
    }
    const start = viewer.clock.startTime;
    const stop = viewer.clock.stopTime;
    // The Earth's true orientation (IAU 2006 XYS, in Cesium's Assets) for the inertial positions.
    await Cesium.Transforms.preloadIcrfFixed(new Cesium.TimeInterval({ start, stop }));

    // The ground track: the sub-craft points, one a minute (at most 2000), on the surface.
    const span = Cesium.JulianDate.secondsDifference(stop, start);
    const steps = Math.max(2, Math.min(2000, Math.ceil(span / 60)));
    const track = [];
    for (let k = 0; k <= steps; k++) {
      const when = Cesium.JulianDate.addSeconds(start, (span * k) / steps, new Cesium.JulianDate());
      const p = craft.position.getValue(when);
      if (!p) continue;
      const c = Cesium.Cartographic.fromCartesian(p);
      track.push(Cesium.Cartesian3.fromRadians(c.longitude, c.latitude, 0));
    }
    viewer.entities.add({
      id: 'ground-track',
      polyline: { positions: track, width: 1.5, material: Cesium.Color.fromCssColorString('#4ea1ff'), arcType: Cesium.ArcType.NONE },
    });
    const first = craft.position.getValue(start);
    viewer.entities.add({
      id: 'start',
      position: first,
      point: { pixelSize: 9, color: Cesium.Color.fromCssColorString('#3ddc84'), outlineColor: Cesium.Color.BLACK, outlineWidth: 1 },
      label: { text: 'start', font: '12px sans-serif', pixelOffset: new Cesium.Cartesian2(0, -16), fillColor: Cesium.Color.WHITE },
    });
    // The whole Earth, centred under the start.
    const under = Cesium.Cartographic.fromCartesian(first);
    viewer.camera.setView({ destination: Cesium.Cartesian3.fromRadians(under.longitude, under.latitude, 2.2e7) });

    // What a reader (or a test) can check of what Cesium made of the file.
    const inertial = craft.position.getValueInReferenceFrame(start, Cesium.ReferenceFrame.INERTIAL);
    Object.assign(this.container.dataset, {
      entities: String(source.entities.values.length),
      craft: craft.id,
      startInertialM: inertial ? [inertial.x, inertial.y, inertial.z].map((v) => v.toFixed(3)).join(',') : '',
      spanS: String(span),
      trackPoints: String(track.length),
    });
    await this.whenDrawn();
    this.container.dataset.ready = 'true';
  }

  // Resolves once the imagery tiles in view are in and a frame with them has been drawn.
  whenDrawn() {
    const scene = this.viewer.scene;
    return new Promise((resolve) => {
      const check = () => {
        if (scene.globe.tilesLoaded) {
          scene.postRender.removeEventListener(check);
          resolve();
        } else {
          scene.requestRender();
        }
      };
      scene.postRender.addEventListener(check);
      scene.requestRender();
    });
  }

  destroy() {
    if (this.viewer && !this.viewer.isDestroyed()) this.viewer.destroy();
    this.viewer = null;
    delete this.container.dataset.ready;
  }
}
