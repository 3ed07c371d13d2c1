// Shared by the pages (twin.js, live.js): the opening view, off the mask view.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

/** The scene's camera (the exporter's ``camera``: position, target, up, fov, fit, clipping) and
 * orbit controls about its target. */
export function cameraOf(view, canvas) {
  const camera = new THREE.PerspectiveCamera(view.fov, view.aspect, view.near, view.far);
  camera.position.fromArray(view.position);
  camera.up.fromArray(view.up);
  const controls = new OrbitControls(camera, canvas);
  controls.target.fromArray(view.target);
  camera.lookAt(controls.target);
  controls.update();
  return { camera, controls };
}

/** The camera's field of view for a canvas of ``aspect``, by Blender's sensor fit: the exported
 * fov spans the width (HORIZONTAL) or the height (VERTICAL). */
export function fitCamera(camera, view, aspect) {
  camera.aspect = aspect;
  const half = Math.tan(THREE.MathUtils.degToRad(view.fov) / 2);
  const vertical = view.fit === 'VERTICAL' ? half : half / aspect;
  camera.fov = THREE.MathUtils.radToDeg(2 * Math.atan(vertical));
  camera.updateProjectionMatrix();
}

/** Turn the camera to look at the centre of ``sphere`` from where it stands, near enough that the
 * sphere fills ``fill`` of the narrower field of view, and orbit about that centre. */
export function fitView(camera, controls, sphere, fill = 0.85) {
  const vertical = THREE.MathUtils.degToRad(camera.fov);
  const narrowest = Math.min(vertical, 2 * Math.atan(Math.tan(vertical / 2) * camera.aspect));
  const along = camera.position.clone().sub(sphere.center).normalize();
  camera.position.copy(sphere.center).addScaledVector(along, sphere.radius / (fill * Math.sin(narrowest / 2)));
  controls.target.copy(sphere.center);
  controls.update();
}

/** The bounding sphere of ``object`` as posed, grown to hold the ``extra`` spheres. */
export function boundingSphere(object, ...extra) {
  object.updateMatrixWorld(true);
  const sphere = new THREE.Box3().setFromObject(object).getBoundingSphere(new THREE.Sphere());
  for (const more of extra) sphere.union(more);
  return sphere;
}
